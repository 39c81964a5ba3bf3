// `vorex keys`: the fleet's identities, in an SROS2 keystore (client/keystore.h). `init` makes
// the CA, the DDS governance and the server's enclave; `robot` and `operator` one enclave per
// name; `server` remakes the server's (other host names). Every file is PEM or S/MIME, the
// keys EC P-256; what it wrote is listed on stdout.

#include <cstdio>
#include <ctime>

#include "cli/commands.h"
#include "client/keystore.h"

namespace vorex {
namespace {

Validity MakeValidity(const KeysOptions& o) {
  Validity v;
  v.duration = std::chrono::hours(24) * o.days;
  if (!o.valid_from.empty()) {
    std::tm tm{};
    const char* end = ::strptime(o.valid_from.c_str(), "%Y-%m-%d", &tm);
    if (!end || *end != '\0') {
      throw UsageError("--valid-from: \"" + o.valid_from + "\" is not a date YYYY-MM-DD");
    }
    v.not_before = std::chrono::system_clock::from_time_t(::timegm(&tm));
  }
  return v;
}

void Enclave(const KeysOptions& o, const std::string& name, EnclaveRole role) {
  EnclaveOptions e;
  e.role = role;
  e.validity = MakeValidity(o);
  e.hosts = o.hosts;
  AddEnclave(o.dir, name, e);
  std::printf("%s %s: %s\n", std::string(ToString(role)).c_str(), name.c_str(),
              EnclaveDir(o.dir, name).c_str());
}

}  // namespace

void AddKeysCommands(CLI::App& keys, KeysOptions& o) {
  keys.description(
      "Make the fleet's keys: a CA, the server's certificate, one certificate per robot and "
      "operator (its name in the subject CN), DDS governance and permissions, signed; laid out "
      "as an SROS2 keystore (ROS_SECURITY_KEYSTORE)");
  keys.require_subcommand(1);
  const auto common = [&](CLI::App* sub) {
    sub->add_option("DIR", o.dir, "The keystore directory")->required();
    sub->add_option("--days", o.days, "Days the certificates are valid")
        ->capture_default_str()
        ->check(CLI::Range(1, 36500));
    sub->add_option("--valid-from", o.valid_from,
                    "First day of validity, YYYY-MM-DD (default: now)");
  };
  CLI::App* init = keys.add_subcommand(
      "init", "Create the CA, the DDS governance and the server's enclave (enclaves/vorexd)");
  common(init);
  init->add_option("--host", o.hosts,
                   "A host name or address robots reach the server by (beyond localhost, "
                   "127.0.0.1, ::1); repeatable");
  init->add_flag("--force", o.force, "Replace an existing CA (everything it signed stops working)");
  init->callback([&o] { o.verb = KeysOptions::Verb::kInit; });
  CLI::App* robot = keys.add_subcommand("robot", "One enclave per robot NAME (enclaves/NAME)");
  common(robot);
  robot->add_option("NAME", o.names, "Robot names (the Hello's robot_name)")->required();
  robot->callback([&o] { o.verb = KeysOptions::Verb::kRobot; });
  CLI::App* op = keys.add_subcommand("operator", "An operator's enclave (for vorex ctl over TLS)");
  common(op);
  op->add_option("NAME", o.names, "Operator names")->required();
  op->callback([&o] { o.verb = KeysOptions::Verb::kOperator; });
  CLI::App* server = keys.add_subcommand("server", "Remake the server's enclave");
  common(server);
  server->add_option("--host", o.hosts, "A host name or address of the server; repeatable");
  server->add_option("--name", o.server_name, "The enclave's name")->capture_default_str();
  server->callback([&o] { o.verb = KeysOptions::Verb::kServer; });
}

int RunKeys(const KeysOptions& o) {
  try {
    switch (o.verb) {
      case KeysOptions::Verb::kInit:
        InitKeystore(o.dir, MakeValidity(o), o.force);
        std::printf("ca: %s/public/ca.cert.pem (key %s/private/ca.key.pem)\n", o.dir.c_str(),
                    o.dir.c_str());
        Enclave(o, o.server_name, EnclaveRole::kServer);
        break;
      case KeysOptions::Verb::kRobot:
        for (const std::string& name : o.names) Enclave(o, name, EnclaveRole::kRobot);
        break;
      case KeysOptions::Verb::kOperator:
        for (const std::string& name : o.names) Enclave(o, name, EnclaveRole::kOperator);
        break;
      case KeysOptions::Verb::kServer:
        Enclave(o, o.server_name, EnclaveRole::kServer);
        break;
      case KeysOptions::Verb::kNone:
        break;
    }
  } catch (const KeystoreError& e) {
    std::fprintf(stderr, "vorex keys: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace vorex
