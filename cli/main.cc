// The `vorex` command: run, evaluate and (later) serve multi-robot exploration.
//
// Exit codes: 0 success, 1 a run failed, 2 bad command line or bad input file.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <stdexcept>

#include "cli/commands.h"
#include "cli/training_env.h"
#include "cli/tune_command.h"
#include "policy/learned/learned_strategies.h"

int main(int argc, char** argv) {
  CLI::App app{
      "vorex: multi-robot exploration with Voronoi partitioning and learned goal selection.\n"
      "Run `vorex COMMAND --help` for each command's options."};
  app.require_subcommand(1);
  vorex::RegisterLearnedStrategies();
  app.set_help_all_flag("--help-all", "Print help for every command");

  vorex::SimOptions sim;
  CLI::App* sim_cmd = app.add_subcommand(
      "sim", "Run exploration episodes in-process (simulated fleet + coordinator)");
  vorex::AddSimOptions(*sim_cmd, sim);

  vorex::EvalOptions eval;
  CLI::App* eval_cmd = app.add_subcommand(
      "eval", "Run every strategy on every world over many seeds and print the paper's table 3");
  vorex::AddEvalOptions(*eval_cmd, eval);

  vorex::FleetOptions fleet;
  CLI::App* fleet_cmd = app.add_subcommand(
      "fleet", "Run the simulated fleet as a client of a running vorexd (TCP or DDS)");
  vorex::AddFleetOptions(*fleet_cmd, fleet);

  vorex::TrainOptions train;
  CLI::App* train_cmd = app.add_subcommand(
      "train", "Train a learned strategy (vrptr, vrmatd3, rmatd3, matd3, mappo) in the simulator");
  vorex::AddTrainOptions(*train_cmd, train);

  vorex::TuneOptions tune;
  CLI::App* tune_cmd = app.add_subcommand(
      "tune", "Grid-search utility's weights on training worlds (the tuned baseline for vrptr)");
  vorex::AddTuneOptions(*tune_cmd, tune);

  vorex::RunsOptions runs;
  CLI::App* runs_cmd = app.add_subcommand("runs", "Query the runs stored in a vorex SQLite file");
  CLI::App* runs_list = nullptr;
  CLI::App* runs_show = nullptr;
  CLI::App* runs_prune = nullptr;
  vorex::AddRunsCommands(*runs_cmd, runs, &runs_list, &runs_show, &runs_prune);

  vorex::ExportOptions export_options;
  CLI::App* export_cmd = app.add_subcommand(
      "export", "Write a stored episode as files to look at (MCAP for Foxglove or Lichtblick)");
  vorex::AddExportOptions(*export_cmd, export_options);

  vorex::CtlOptions ctl;
  CLI::App* ctl_cmd = app.add_subcommand("ctl",
                                         "Operate a running vorexd (status, watch, pause, "
                                         "resume, stop, home, retire, restore, target)");
  vorex::AddCtlCommands(*ctl_cmd, ctl);

  vorex::KeysOptions keys;
  CLI::App* keys_cmd = app.add_subcommand(
      "keys", "Make the fleet's CA, certificates and keys, and DDS permissions (a SROS2 keystore)");
  vorex::AddKeysCommands(*keys_cmd, keys);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }

  try {
    if (*sim_cmd) return vorex::RunSim(sim);
    if (*eval_cmd) return vorex::RunEval(eval);
    if (*train_cmd) return vorex::RunTrain(train);
    if (*tune_cmd) return vorex::RunTune(tune);
    if (*fleet_cmd) return vorex::RunFleet(fleet);
    if (*runs_list) return vorex::RunRunsList(runs);
    if (*runs_show) return vorex::RunRunsShow(runs);
    if (*runs_prune) return vorex::RunRunsPrune(runs);
    if (*export_cmd) return vorex::RunExport(export_options);
    if (*ctl_cmd) return vorex::RunCtl(ctl);
    if (*keys_cmd) return vorex::RunKeys(keys);
  } catch (const vorex::UsageError& e) {
    std::fprintf(stderr, "vorex: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vorex: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
