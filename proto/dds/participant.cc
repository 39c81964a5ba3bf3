#include "proto/dds/participant.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <variant>
#include <vector>

#include "proto/dds/announced_locators.h"
#include "proto/dds/loopback_config.h"

namespace vorex::dds {
namespace {

// The domains this process created, with how many Participants use each.
struct DomainUse {
  dds_entity_t domain = 0;  // 0: the domain existed already (made elsewhere); not ours to delete
  int participants = 0;
  bool builtin_loopback = false;  // created with kLoopbackConfig
  // The enclave of the first participant here with DDS Security, while it lives: Cyclone
  // 0.10's access control plugin (one instance per domain) keeps the local permissions of the
  // first secure participant and hands them to every later one (ACCESS_CONTROL_USE_ONE_
  // PERMISSION in its access_control.c), so a second identity would announce the first's
  // permissions and be refused by its peers ("Subject name is invalid").
  std::string enclave;
  int secure_participants = 0;
};
std::mutex domains_mutex;
std::map<uint32_t, DomainUse>& Domains() {
  static std::map<uint32_t, DomainUse> domains;
  return domains;
}

// "secure": the participant had DDS Security (DomainUse::secure_participants).
void ReleaseDomain(uint32_t domain, bool secure) {
  std::lock_guard lock(domains_mutex);
  auto it = Domains().find(domain);
  if (it == Domains().end()) return;
  if (secure && --it->second.secure_participants == 0) it->second.enclave.clear();
  if (--it->second.participants == 0) {
    if (it->second.domain > 0) dds_delete(it->second.domain);
    Domains().erase(it);
  }
}

constexpr dds_duration_t kMaxBlocking = DDS_SECS(10);

}  // namespace

dds_entity_t Check(dds_entity_t rc, const char* what) {
  if (rc < 0) throw DdsError(std::string(what) + ": " + dds_strretcode(rc));
  return rc;
}

Guid ToGuid(const dds_guid_t& guid) {
  Guid out;
  static_assert(sizeof(guid.v) == out.size());
  std::memcpy(out.data(), guid.v, out.size());
  return out;
}

QosPtr SecurityQos(const std::string& enclave) {
  namespace fs = std::filesystem;
  QosPtr qos(dds_create_qos());
  const fs::path dir(enclave);
  const auto file = [&](const char* property, const char* name) {
    const fs::path path = fs::absolute(dir / name);
    if (!fs::exists(path)) {
      throw DdsError("DDS Security: " + path.string() + ": no such file (enclave " + enclave + ")");
    }
    dds_qset_prop(qos.get(), property, ("file:" + path.string()).c_str());
  };
  file("dds.sec.auth.identity_ca", "identity_ca.cert.pem");
  file("dds.sec.auth.identity_certificate", "cert.pem");
  file("dds.sec.auth.private_key", "key.pem");
  file("dds.sec.access.permissions_ca", "permissions_ca.cert.pem");
  file("dds.sec.access.governance", "governance.p7s");
  file("dds.sec.access.permissions", "permissions.p7s");
  const std::string plugins = VOREX_DDS_SECURITY_DIR;
  dds_qset_prop(qos.get(), "dds.sec.auth.library.path",
                (plugins + "/libdds_security_auth.so").c_str());
  dds_qset_prop(qos.get(), "dds.sec.auth.library.init", "init_authentication");
  dds_qset_prop(qos.get(), "dds.sec.auth.library.finalize", "finalize_authentication");
  dds_qset_prop(qos.get(), "dds.sec.crypto.library.path",
                (plugins + "/libdds_security_crypto.so").c_str());
  dds_qset_prop(qos.get(), "dds.sec.crypto.library.init", "init_crypto");
  dds_qset_prop(qos.get(), "dds.sec.crypto.library.finalize", "finalize_crypto");
  dds_qset_prop(qos.get(), "dds.sec.access.library.path",
                (plugins + "/libdds_security_ac.so").c_str());
  dds_qset_prop(qos.get(), "dds.sec.access.library.init", "init_access_control");
  dds_qset_prop(qos.get(), "dds.sec.access.library.finalize", "finalize_access_control");
  return qos;
}

Participant::Participant(uint32_t domain, const std::string& config,
                         const std::string& security_enclave)
    : domain_(domain) {
  const QosPtr security = security_enclave.empty() ? nullptr : SecurityQos(security_enclave);
  {
    std::lock_guard lock(domains_mutex);
    DomainUse& use = Domains()[domain];
    if (!security_enclave.empty()) {
      const std::string canonical = std::filesystem::weakly_canonical(security_enclave).string();
      if (use.secure_participants > 0 && use.enclave != canonical) {
        throw DdsError("DDS Security: enclave " + security_enclave + ": this process has a " +
                       "participant on domain " + std::to_string(domain) + " with enclave " +
                       use.enclave +
                       " already, and Cyclone DDS 0.10 gives every secure participant of a "
                       "domain in one process the permissions of the first: one identity per "
                       "process (one `vorex fleet --robots 1` per robot)");
      }
      use.enclave = canonical;
      ++use.secure_participants;
      secure_ = true;
    }
    const char* env = std::getenv("CYCLONEDDS_URI");
    const bool builtin = config.empty() && (env == nullptr || *env == '\0');
    if (use.participants == 0 && (!config.empty() || builtin)) {
      // A bare path is a file; anything else (XML, file:// URIs) goes to Cyclone as it is.
      const bool bare_path =
          !builtin && config.front() != '<' && config.find("://") == std::string::npos;
      const std::string uri = builtin ? kLoopbackConfig : bare_path ? "file://" + config : config;
      const dds_entity_t created = dds_create_domain(domain, uri.c_str());
      if (created < 0 && created != DDS_RETCODE_PRECONDITION_NOT_MET) {
        Domains().erase(domain);
        throw DdsError("dds_create_domain(" + std::to_string(domain) + "): " +
                       dds_strretcode(created) + " (is the Cyclone DDS configuration valid?)");
      }
      use.domain = created > 0 ? created : 0;
      use.builtin_loopback = builtin && created > 0;
    }
    ++use.participants;
    builtin_loopback_ = use.builtin_loopback;
  }
  participant_ = dds_create_participant(domain, security.get(), nullptr);
  if (participant_ < 0) {
    const dds_entity_t rc = participant_;
    ReleaseDomain(domain, secure_);
    throw DdsError("dds_create_participant(" + std::to_string(domain) + "): " + dds_strretcode(rc) +
                   (security_enclave.empty()
                        ? std::string()
                        : " (DDS Security with enclave " + security_enclave +
                              ": its certificate, governance or permissions were refused)"));
  }
  dds_guid_t guid;
  if (dds_get_guid(participant_, &guid) == DDS_RETCODE_OK) guid_ = ToGuid(guid);
  domain_state_ = vorex_dds_domain_of(participant_);
}

bool IsLoopback(const Locator& l) {
  constexpr int32_t kUdpV4 = 1, kUdpV6 = 2, kTcpV4 = 4, kTcpV6 = 8, kSharedMemory = 16;
  const auto& a = l.address;
  auto zero = [&](size_t from, size_t to) {
    return std::all_of(a.begin() + from, a.begin() + to, [](uint8_t b) { return b == 0; });
  };
  switch (l.kind) {
    case kUdpV4:
    case kTcpV4:
      return a[12] == 127;
    case kUdpV6:
    case kTcpV6:
      if (zero(0, 15) && a[15] == 1) return true;                            // ::1
      return zero(0, 10) && a[10] == 0xff && a[11] == 0xff && a[12] == 127;  // ::ffff:127/104
    case kSharedMemory:
      return true;
    default:
      return false;
  }
}

PeerHost HostOfLocators(const std::vector<Locator>& locators) {
  if (locators.empty()) return PeerHost::kElsewhere;
  return std::all_of(locators.begin(), locators.end(),
                     [](const Locator& l) { return IsLoopback(l); })
             ? PeerHost::kLoopback
             : PeerHost::kElsewhere;
}

std::string AddressOfLocators(const std::vector<Locator>& locators) {
  if (locators.empty()) return "no locator";
  constexpr int32_t kUdpV4 = 1, kUdpV6 = 2, kTcpV4 = 4, kTcpV6 = 8;
  std::vector<std::string> names;
  for (const Locator& l : locators) {
    if (IsLoopback(l)) continue;
    const auto& a = l.address;
    char text[64];
    if (l.kind == kUdpV4 || l.kind == kTcpV4) {
      if (a[12] >= 224 && a[12] <= 239) continue;  // multicast
      std::snprintf(text, sizeof text, "%u.%u.%u.%u", a[12], a[13], a[14], a[15]);
    } else if (l.kind == kUdpV6 || l.kind == kTcpV6) {
      if (a[0] == 0xff) continue;  // multicast
      std::string v6;
      for (size_t i = 0; i < 16; i += 2) {
        char group[8];
        std::snprintf(group, sizeof group, "%x", (a[i] << 8) | a[i + 1]);
        v6 += (i ? ":" : "") + std::string(group);
      }
      std::snprintf(text, sizeof text, "%s", v6.c_str());
    } else {
      continue;
    }
    names.emplace_back(text);
  }
  if (names.empty()) {
    return HostOfLocators(locators) == PeerHost::kLoopback ? "loopback" : "no unicast locator";
  }
  std::sort(names.begin(), names.end());
  names.erase(std::unique(names.begin(), names.end()), names.end());
  std::string joined;
  for (const std::string& n : names) joined += (joined.empty() ? "" : ",") + n;
  return joined;
}

PeerHost Participant::PeerHostOf(const Guid& guid) const {
  const auto locators = LocatorsOf(guid);
  if (const PeerHost* host = std::get_if<PeerHost>(&locators)) return *host;
  return HostOfLocators(std::get<std::vector<Locator>>(locators));
}

std::string Participant::PeerAddressOf(const Guid& guid) const {
  const auto locators = LocatorsOf(guid);
  if (const PeerHost* host = std::get_if<PeerHost>(&locators)) {
    return *host == PeerHost::kThisProcess ? "this process" : "unknown participant";
  }
  return AddressOfLocators(std::get<std::vector<Locator>>(locators));
}

std::variant<std::vector<Locator>, PeerHost> Participant::LocatorsOf(const Guid& guid) const {
  if (domain_state_ == nullptr) return PeerHost::kUnknown;
  std::vector<vorex_dds_locator> found(16);
  int n = vorex_dds_announced_locators(domain_state_, guid.data(), found.data(),
                                       static_cast<int>(found.size()));
  if (n > static_cast<int>(found.size())) {
    found.resize(static_cast<size_t>(n));
    n = vorex_dds_announced_locators(domain_state_, guid.data(), found.data(), n);
  }
  if (n == VOREX_DDS_PEER_LOCAL) return PeerHost::kThisProcess;
  if (n < 0) return PeerHost::kUnknown;
  std::vector<Locator> locators;
  for (int i = 0; i < n && i < static_cast<int>(found.size()); ++i) {
    Locator l;
    l.kind = found[static_cast<size_t>(i)].kind;
    l.port = found[static_cast<size_t>(i)].port;
    std::memcpy(l.address.data(), found[static_cast<size_t>(i)].address, l.address.size());
    locators.push_back(l);
  }
  return locators;
}

Participant::~Participant() {
  dds_delete(participant_);
  ReleaseDomain(domain_, secure_);
}

QosPtr SessionQos() {
  QosPtr qos(dds_create_qos());
  dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, kMaxBlocking);
  dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_ALL, 0);
  return qos;
}

QosPtr ScanReaderQos(bool reliable) {
  if (reliable) return SessionQos();
  QosPtr qos(dds_create_qos());
  dds_qset_reliability(qos.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 10);
  return qos;
}

QosPtr GoalPoseQos() {
  QosPtr qos(dds_create_qos());
  dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, kMaxBlocking);
  dds_qset_durability(qos.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 1);
  return qos;
}

QosPtr MapQos() { return GoalPoseQos(); }

uint32_t MatchedCount(dds_entity_t endpoint, bool is_writer) {
  if (is_writer) {
    dds_publication_matched_status_t status;
    if (dds_get_publication_matched_status(endpoint, &status) != DDS_RETCODE_OK) return 0;
    return status.current_count;
  }
  dds_subscription_matched_status_t status;
  if (dds_get_subscription_matched_status(endpoint, &status) != DDS_RETCODE_OK) return 0;
  return status.current_count;
}

bool MatchedWith(dds_entity_t endpoint, bool is_writer, const Guid& participant) {
  std::vector<dds_instance_handle_t> handles(64);
  dds_return_t n = 0;
  for (;;) {
    n = is_writer ? dds_get_matched_subscriptions(endpoint, handles.data(), handles.size())
                  : dds_get_matched_publications(endpoint, handles.data(), handles.size());
    if (n < 0) return false;
    if (static_cast<size_t>(n) <= handles.size()) break;
    handles.resize(static_cast<size_t>(n));
  }
  for (dds_return_t i = 0; i < n; ++i) {
    dds_builtintopic_endpoint_t* data =
        is_writer ? dds_get_matched_subscription_data(endpoint, handles[i])
                  : dds_get_matched_publication_data(endpoint, handles[i]);
    if (data == nullptr) continue;
    const bool same = ToGuid(data->participant_key) == participant;
    dds_builtintopic_free_endpoint(data);
    if (same) return true;
  }
  return false;
}

std::optional<IncompatibleQos> TakeIncompatibleQos(dds_entity_t reader) {
  dds_requested_incompatible_qos_status_t status;
  if (dds_get_requested_incompatible_qos_status(reader, &status) != DDS_RETCODE_OK ||
      status.total_count_change <= 0) {
    return std::nullopt;
  }
  static const std::map<uint32_t, const char*> kNames = {
      {DDS_USERDATA_QOS_POLICY_ID, "USER_DATA"},
      {DDS_DURABILITY_QOS_POLICY_ID, "DURABILITY"},
      {DDS_PRESENTATION_QOS_POLICY_ID, "PRESENTATION"},
      {DDS_DEADLINE_QOS_POLICY_ID, "DEADLINE"},
      {DDS_LATENCYBUDGET_QOS_POLICY_ID, "LATENCY_BUDGET"},
      {DDS_OWNERSHIP_QOS_POLICY_ID, "OWNERSHIP"},
      {DDS_LIVELINESS_QOS_POLICY_ID, "LIVELINESS"},
      {DDS_PARTITION_QOS_POLICY_ID, "PARTITION"},
      {DDS_RELIABILITY_QOS_POLICY_ID, "RELIABILITY"},
      {DDS_DESTINATIONORDER_QOS_POLICY_ID, "DESTINATION_ORDER"},
      {DDS_TYPE_CONSISTENCY_ENFORCEMENT_QOS_POLICY_ID, "TYPE_CONSISTENCY_ENFORCEMENT"},
      {DDS_DATA_REPRESENTATION_QOS_POLICY_ID, "DATA_REPRESENTATION"},
  };
  auto name = kNames.find(status.last_policy_id);
  return IncompatibleQos{
      static_cast<uint32_t>(status.total_count_change),
      name != kNames.end() ? name->second : "policy " + std::to_string(status.last_policy_id)};
}

std::optional<Guid> WriterParticipant(dds_entity_t reader,
                                      dds_instance_handle_t publication_handle) {
  dds_builtintopic_endpoint_t* data = dds_get_matched_publication_data(reader, publication_handle);
  if (data == nullptr) return std::nullopt;
  const Guid guid = ToGuid(data->participant_key);
  dds_builtintopic_free_endpoint(data);
  return guid;
}

dds_entity_t MakeTopic(dds_entity_t participant, const dds_topic_descriptor_t& descriptor,
                       const std::string& name) {
  return Check(dds_create_topic(participant, &descriptor, name.c_str(), nullptr, nullptr),
               ("dds_create_topic " + name).c_str());
}

}  // namespace vorex::dds
