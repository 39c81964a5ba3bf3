#pragma once
// The subcommands of `vorex`, each an options struct, a function that declares its flags, and
// a function that runs it (returning the process exit code).

#include <CLI/CLI.hpp>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "client/tls_files.h"

namespace vorex {

// A bad flag value or input file discovered after parsing: exit code 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct EpisodeFlags {
  int robots = 2;
  std::optional<int> max_steps;
  double max_time_s = 3600.0;
  double target_coverage = 0.9;
  std::string schedule = "sync";
  double noise_m = 0.0;
  bool unknown_start = false;  // issue 14
  double odom_drift = 0.0;
  double start_spread_m = 3.0;
  int alignment_confirmations = 1;
  int alignment_witnesses = 2;
};
void AddEpisodeFlags(CLI::App& app, EpisodeFlags& flags);
// --world, --seed and --episodes, as `vorex sim` and `vorex fleet` take them.
void AddWorldFlags(CLI::App& app, std::string& world, uint64_t& seed, int& episodes);

// What --db records beyond the decisions (cli/episodes.h EpisodeRecordingOptions).
struct RecordFlags {
  double pose_interval_s = 0.2;  // [s]; 0: every observation
  bool record_scans = false;
  int snapshot_every = 1;  // decision rounds; 0: only the final map
};
// --pose-interval, --record-scans and --snapshot-every, as `vorex sim` and `vorex eval` take them.
void AddRecordFlags(CLI::App& app, RecordFlags& flags);
struct EpisodeRecordingOptions;
EpisodeRecordingOptions MakeRecordingOptions(const RecordFlags& flags);
// The run configuration `vorex sim --db` and `vorex eval --db` store: the episode and
// recording flags (each command adds its own keys).
nlohmann::json RecordedRunConfig(const EpisodeFlags& episode, const RecordFlags& record);

struct SimOptions {
  std::string world = "hall";
  std::string strategy = "cost";
  uint64_t seed = 7;
  int episodes = 1;
  bool json = false;
  bool verbose = false;
  std::string png;
  std::string db;      // record the run in this SQLite file when set
  std::string policy;  // a learned strategy's checkpoint; empty: the shipped one
  EpisodeFlags episode;
  RecordFlags record;
};
void AddSimOptions(CLI::App& app, SimOptions& options);
int RunSim(const SimOptions& options);

struct RunsOptions {
  std::string db = "vorex.db";
  bool json = false;
  int64_t run = 0;  // for `runs show`
  // For `runs prune`: the retention limits (at least one) and how to apply them.
  std::optional<int> keep;                // keep the newest N ended runs
  std::optional<double> older_than_days;  // [days] delete only runs that ended before
  bool dry_run = false;
  bool vacuum = false;
};
// Declares `runs list`, `runs show` and `runs prune`. `runs prune` runs from its own parse
// callback and ends the process with its exit code (0, 1 on a storage error, 2 on bad input);
// list and show are returned for the caller to run.
void AddRunsCommands(CLI::App& runs, RunsOptions& options, CLI::App** list, CLI::App** show,
                     CLI::App** prune);
int RunRunsList(const RunsOptions& options);
int RunRunsShow(const RunsOptions& options);
int RunRunsPrune(const RunsOptions& options);

struct ExportOptions {
  int64_t run = 0;
  // The episode's index within the run: the one the MCAP holds (0 when not given); the HTML
  // report holds every episode of the run unless it is given.
  std::optional<int> episode;
  std::string db = "vorex.db";
  std::string mcap;  // write the episode as an MCAP file when set
  std::string html;  // write the run as a self-contained HTML report when set
};
void AddExportOptions(CLI::App& app, ExportOptions& options);
int RunExport(const ExportOptions& options);

struct EvalOptions {
  std::string worlds = "corridor,hall,office";
  std::string strategies = "nearest,cost,utility,rrt,voronoi";
  int seeds = 50;
  uint64_t first_seed = 1;
  int jobs = 2;
  bool json = false;
  std::string policies;  // ALGO=FILE,...: checkpoints for learned strategies
  // Paired comparisons, each "A,B" (or several pairs in one: "A,B,C,D"): A - B per seed.
  std::vector<std::string> compare;
  std::string db;  // record every episode in this SQLite file (one run) when set
  EpisodeFlags episode;
  RecordFlags record;
};
void AddEvalOptions(CLI::App& app, EvalOptions& options);
int RunEval(const EvalOptions& options);

struct FleetOptions {
  std::string server = "tcp://127.0.0.1:7411";
  std::string token;
  std::string world = "hall";
  uint64_t seed = 7;
  int episodes = 1;
  double timeout_s = 60.0;
  double reconnect_s = 0.0;  // [s] RemoteFleetOptions::reconnect_timeout; 0: none
  bool json = false;
  std::string png;
  std::string dds_config;   // Cyclone DDS configuration for dds:// servers
  std::string dds_enclave;  // dds://: each robot's DDS Security enclave ("{robot}": its name)
  // Several fleet processes in one episode: each robot's name is this prefix and its own
  // ("robot0" ...), and the first round waits for "fleet_size" robots (0: --robots).
  std::string name_prefix;
  int fleet_size = 0;
  // tls://: each robot's certificate and key ("{robot}" in the paths stands for its name) and
  // the fleet's CA.
  TlsFiles tls;
  EpisodeFlags episode;
};
void AddFleetOptions(CLI::App& app, FleetOptions& options);
int RunFleet(const FleetOptions& options);

// `vorex ctl`: an operator's command to a running vorexd (cli/ctl_command.cc).
struct CtlOptions {
  enum class Verb {
    kNone,
    kStatus,
    kWatch,
    kPause,
    kResume,
    kStop,
    kHome,
    kRetire,
    kRestore,
    kTarget
  };
  std::string server = "tcp://127.0.0.1:7411";
  std::string token;  // the operator token (vorexd --operator-token)
  bool json = false;
  double timeout_s = 10.0;  // [s] per answer
  Verb verb = Verb::kNone;
  std::string robot;         // retire, restore
  double target = 0.0;       // target
  std::optional<int> count;  // watch: stop after this many events
  TlsFiles tls;              // tls://: the operator's certificate and key, the fleet's CA
};
// Declares `ctl`'s flags and its subcommands on "ctl".
void AddCtlCommands(CLI::App& ctl, CtlOptions& options);
int RunCtl(const CtlOptions& options);

// --tls-cert, --tls-key, --tls-ca, as `vorex fleet` and `vorex ctl` take them ("whose": the
// certificate's owner, for the help).
void AddTlsFlags(CLI::App& app, TlsFiles& files, const std::string& whose);

// `vorex keys`: the fleet's CA, certificates, keys and DDS permissions (cli/keys_command.cc,
// client/keystore.h).
struct KeysOptions {
  enum class Verb { kNone, kInit, kRobot, kOperator, kServer };
  Verb verb = Verb::kNone;
  std::string dir;
  std::vector<std::string> names;
  std::vector<std::string> hosts;  // server: subjectAltNames beyond localhost
  std::string server_name = "vorexd";
  int days = 365;
  std::string valid_from;  // YYYY-MM-DD (UTC); empty: now
  bool force = false;
};
void AddKeysCommands(CLI::App& keys, KeysOptions& options);
int RunKeys(const KeysOptions& options);

// Shared by the commands: the episode config of "flags" with "seed"; the world of a --world
// value, or UsageError naming the flag; a check that a strategy name is known.
struct EpisodeConfig;
class World;
EpisodeConfig MakeEpisodeConfig(const EpisodeFlags& flags, uint64_t seed);
World LoadWorldOrUsageError(const std::string& spec);
// "a,b,,c" -> {"a", "b", "c"}: the items of a comma-separated flag value, empty ones dropped.
std::vector<std::string> SplitCommaList(const std::string& list);
void CheckStrategy(const std::string& name, const char* flag, const std::string& policy = "");

}  // namespace vorex
