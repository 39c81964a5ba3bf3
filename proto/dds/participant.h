#pragma once
// What the DDS transport (server/) and the DDS link (client/) share below the messages: joining
// a domain with an explicit Cyclone DDS configuration, the QoS of every vorex topic (one place,
// so both sides always agree), and who is matched with whom. Cyclone DDS C API.
//
// Errors from Cyclone are thrown as DdsError, naming the call and Cyclone's return code.

#include <dds/dds.h>

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace vorex::dds {

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws DdsError "what: <Cyclone's text for rc>" when "rc" (an entity handle or a return
// code) is negative; returns it otherwise.
dds_entity_t Check(dds_entity_t rc, const char* what);

using Guid = std::array<uint8_t, 16>;

// A DDSI locator: where a participant says it can be reached.
struct Locator {
  int32_t kind = 0;  // 1 UDPv4, 2 UDPv6, 4 TCPv4, 8 TCPv6, 16 shared memory (DDSI's values)
  uint32_t port = 0;
  std::array<uint8_t, 16> address{};  // IPv4 in the last 4 bytes
};

// Whether "locator" reaches only this host: IPv4 127.0.0.0/8, IPv6 ::1 or ::ffff:127.x.y.z
// (UDP or TCP), or shared memory. Multicast and every other address are not.
bool IsLoopback(const Locator& locator);

// Where a participant runs, as far as DDS discovery tells.
enum class PeerHost {
  kUnknown,      // no participant of that GUID is known (not discovered, or gone)
  kThisProcess,  // a participant of this process
  kLoopback,     // it announced locators, and all of them are loopback (IsLoopback)
  kElsewhere,    // it announced no locator, or at least one that is not loopback
};
// The PeerHost of a remote participant that announced "locators".
PeerHost HostOfLocators(const std::vector<Locator>& locators);
// A name for where a participant that announced "locators" runs, the key by which the server
// counts failed authentication per peer: its unicast UDP/TCP addresses that are not loopback,
// sorted and comma-separated ("192.168.1.20", "fe80::1"); "loopback" when all are loopback
// (or shared memory); "no locator" when there is none. Multicast addresses name no host and
// are left out.
std::string AddressOfLocators(const std::vector<Locator>& locators);

// A DomainParticipant on "domain", and the domain it lives in. Cyclone has at most one instance
// of a domain per process: the first Participant of a domain in this process creates it with
// "config" (an XML document, "file:///path" as CYCLONEDDS_URI takes, or a bare file path;
// empty: the configuration in CYCLONEDDS_URI when that is set, else the built-in copy of
// deploy/cyclonedds-loopback.xml); later ones on the same domain share it and their "config"
// is ignored. The domain is deleted with the last Participant made here. Deleting the
// participant deletes every reader, writer, topic and condition created in it.
//
// "security_enclave": an enclave directory of a keystore (client/keystore.h: cert.pem, key.pem,
// identity_ca.cert.pem, permissions_ca.cert.pem, governance.p7s, permissions.p7s): the
// participant runs DDS Security (Cyclone's authentication, access control and cryptography
// plugins) with that identity and permissions. Empty: none. One enclave per domain and process
// (Cyclone 0.10 gives every secure participant of a domain in a process the first one's
// permissions): a participant with another enclave where one lives already throws DdsError.
class Participant {
 public:
  // Throws DdsError when the domain cannot be created or joined (bad configuration, no usable
  // interface, no free participant index), or a security file is missing or refused (the
  // message names the enclave; Cyclone's log says which check failed).
  Participant(uint32_t domain, const std::string& config, const std::string& security_enclave = "");
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  dds_entity_t handle() const { return participant_; }
  uint32_t domain() const { return domain_; }
  // The participant's GUID (16 bytes, prefix then entity id), as remote endpoints report it
  // in dds_builtintopic_endpoint_t::participant_key.
  const Guid& guid() const { return guid_; }
  // Whether the domain runs the built-in loopback configuration (so that every peer is on this
  // host).
  bool builtin_loopback() const { return builtin_loopback_; }
  // Where the participant "guid" of this domain runs: read from the locators it announced in
  // its SPDP message (unicast and multicast, for user data and discovery), which Cyclone keeps
  // for every discovered participant. A peer can announce what it likes, so this tells
  // robots that are configured for loopback only (CYCLONEDDS_URI with lo) from robots on a
  // network, not friend from foe; Cyclone itself trusts it the same way.
  PeerHost PeerHostOf(const Guid& guid) const;
  // AddressOfLocators of the participant "guid"; "this process" or "unknown participant" when
  // PeerHostOf would say kThisProcess or kUnknown.
  std::string PeerAddressOf(const Guid& guid) const;

 private:
  uint32_t domain_;
  dds_entity_t participant_ = 0;
  Guid guid_{};
  bool builtin_loopback_ = false;
  bool secure_ = false;           // with DDS Security
  void* domain_state_ = nullptr;  // Cyclone's, for PeerHostOf (proto/dds/announced_locators.h)
  // The locators "guid" announced; kThisProcess or kUnknown instead when there are none to read.
  std::variant<std::vector<Locator>, PeerHost> LocatorsOf(const Guid& guid) const;
};

Guid ToGuid(const dds_guid_t& guid);

// QoS of the vorex topics (proto/README.md, section DDS, explains each choice). The caller
// owns the returned dds_qos_t and frees it with dds_delete_qos (QosPtr does).
struct QosDeleter {
  void operator()(dds_qos_t* qos) const { dds_delete_qos(qos); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

// Session messages (the vorex types), scan and pose from a vorex link: reliable, volatile,
// keep all: nothing is dropped, and the writer blocks (at most "max_blocking") rather than
// drop when the reader falls behind.
QosPtr SessionQos();
// The participant QoS of DDS Security with the enclave "enclave" (see Participant); throws
// DdsError naming a missing file.
QosPtr SecurityQos(const std::string& enclave);
// The server's reader of rt/<robot>/scan: "reliable" as SessionQos (matches reliable writers
// only), else best effort keep last 10 (matches any writer, e.g. ROS 2's SensorDataQoS).
QosPtr ScanReaderQos(bool reliable);
// rt/<robot>/pose reader: reliable keep all (as SessionQos).
// rt/<robot>/goal_pose: reliable, transient local, keep last 1 (a late Nav2 gets the goal).
QosPtr GoalPoseQos();
// rt/map: reliable, transient local, keep last 1, as Nav2's map_server publishes it.
QosPtr MapQos();

// Whether "endpoint" (a reader or a writer) is matched with at least one remote endpoint of
// the participant with GUID "participant".
bool MatchedWith(dds_entity_t endpoint, bool is_writer, const Guid& participant);
// How many endpoints "endpoint" is matched with (publication / subscription matched status).
uint32_t MatchedCount(dds_entity_t endpoint, bool is_writer);

// How many remote writers "reader" has found with a QoS it cannot match since the last call
// (Cyclone's requested_incompatible_qos status, which the call resets), and the policy that
// failed last; nullopt when there were none.
struct IncompatibleQos {
  uint32_t new_writers = 0;
  std::string policy;  // "RELIABILITY", "DURABILITY", ... (the DDS QosPolicy name)
};
std::optional<IncompatibleQos> TakeIncompatibleQos(dds_entity_t reader);

// The participant GUID of the writer of a sample that "reader" received with
// "publication_handle" (dds_sample_info_t); nullopt when the writer is no longer known.
std::optional<Guid> WriterParticipant(dds_entity_t reader,
                                      dds_instance_handle_t publication_handle);

// Takes every sample "reader" holds, in order, calling f(const T& sample, const
// dds_sample_info_t& info) for each (also for invalid samples, which carry only a state:
// check info.valid_data). Returns how many there were, or a negative Cyclone return code.
template <class T, class F>
int TakeAll(dds_entity_t reader, F&& f) {
  constexpr int kBatch = 32;
  int total = 0;
  for (;;) {
    void* samples[kBatch] = {nullptr};
    dds_sample_info_t infos[kBatch];
    const dds_return_t n = dds_take(reader, samples, infos, kBatch, kBatch);  // loaned
    if (n < 0) return total > 0 ? total : n;
    for (dds_return_t i = 0; i < n; ++i) f(*static_cast<const T*>(samples[i]), infos[i]);
    if (n > 0) dds_return_loan(reader, samples, n);
    total += n;
    if (n < kBatch) return total;
  }
}

// A topic of "descriptor" named "name" in "participant" (created, or found when it exists).
dds_entity_t MakeTopic(dds_entity_t participant, const dds_topic_descriptor_t& descriptor,
                       const std::string& name);

}  // namespace vorex::dds
