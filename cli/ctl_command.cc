// `vorex ctl`: the operator's command line for a running vorexd (protocol version 2 over TCP,
// proto/README.md "The operator's session"). One connection per invocation: OperatorHello,
// then one command, one StatusRequest, or the event stream.
//
// Exit codes: 0 done (or, for `watch`, the stream ended as asked), 1 the server was unreachable,
// refused the token or the command, or went away; 2 bad command line.

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>

#include "cli/commands.h"
#include "client/robot_link.h"
#include "proto/convert.h"

namespace vorex {
namespace {

// A failure to report as "vorex ctl: ..." with exit code 1.
class CtlError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string Json(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  std::string out;
  (void)google::protobuf::util::MessageToJsonString(message, &out, options);
  return out;
}

// The next message, or CtlError: an Error from the server, a Bye, a closed link, or nothing
// within "timeout".
wire::ServerMessage Next(RobotLink& link, std::chrono::milliseconds timeout, const char* what) {
  std::optional<wire::ServerMessage> m;
  try {
    m = link.Receive(timeout);
  } catch (const LinkError& e) {
    throw CtlError(std::string("the server closed the connection while waiting for ") + what +
                   " (" + e.what() + ")");
  }
  if (!m) {
    throw CtlError(std::string("no ") + what + " from " + link.Describe() + " within " +
                   std::to_string(timeout.count()) + " ms");
  }
  if (m->has_bye()) throw CtlError("the server ended the session: " + m->bye().reason());
  return std::move(*m);
}

std::string Pose(const wire::Pose2& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.2f, %.2f, %.2f)", p.x(), p.y(), p.yaw());
  return buf;
}

std::string Point(const wire::Pose2& p) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "(%.2f, %.2f)", p.x(), p.y());
  return buf;
}

std::string Reason(wire::Goal::NoTargetReason reason) {
  return Lower(wire::Goal::NoTargetReason_Name(reason));
}

void PrintStatus(const wire::FleetStatus& s) {
  const std::string state = Lower(wire::FleetStatus::EpisodeState_Name(s.state()));
  if (s.state() == wire::FleetStatus::NO_EPISODE) {
    std::printf("no episode open (run %llu, strategy %s, %u operator(s))\n",
                static_cast<unsigned long long>(s.run_id()), s.strategy().c_str(), s.operators());
    return;
  }
  std::printf("episode %llu (run %llu): %s, strategy %s, step %u, %u rounds, known share %.3f",
              static_cast<unsigned long long>(s.episode_id()),
              static_cast<unsigned long long>(s.run_id()), state.c_str(), s.strategy().c_str(),
              s.step(), s.rounds(), s.known_share());
  if (s.target_coverage() > 0.0) std::printf(", target %.3f", s.target_coverage());
  std::printf(", %u operator(s)\n", s.operators());
  std::printf("%-16s %4s %-15s %-24s %-16s %6s %10s\n", "robot", "id", "state", "pose", "goal",
              "goals", "heard [s]");
  for (const wire::RobotStatus& r : s.robots()) {
    std::string goal = r.has_goal() ? Point(r.goal()) : "-";
    if (!r.has_goal() && r.no_target_reason() != wire::Goal::NO_TARGET_REASON_UNSPECIFIED) {
      goal = "none: " + Reason(r.no_target_reason());
    }
    std::printf("%-16s %4u %-15s %-24s %-16s %6u %10.1f\n", r.name().c_str(), r.robot_id(),
                Lower(wire::RobotStatus::State_Name(r.state())).c_str(), Pose(r.pose()).c_str(),
                goal.c_str(), r.goals(), r.since_last_message_s());
  }
}

void PrintEvent(const wire::FleetEvent& e) {
  std::string line = Lower(wire::FleetEvent::Kind_Name(e.kind()));
  char head[64];
  std::snprintf(head, sizeof head, "%9.2f s  episode %llu  ", e.stamp_s(),
                static_cast<unsigned long long>(e.episode_id()));
  std::string text = head + line;
  const auto robot = [&] {
    return " " + e.robot_name() + " (" + std::to_string(e.robot_id()) + ")";
  };
  switch (e.kind()) {
    case wire::FleetEvent::ROBOT_JOINED:
    case wire::FleetEvent::ROBOT_LEFT:
    case wire::FleetEvent::ROBOT_DROPPED:
    case wire::FleetEvent::ROBOT_RETIRED:
    case wire::FleetEvent::ROBOT_RESTORED:
      text += robot();
      break;
    case wire::FleetEvent::GOAL_GIVEN:
      text += robot();
      if (e.step() > 0) text += " step " + std::to_string(e.step());
      text +=
          e.has_goal() ? " -> " + Point(e.goal()) : " no target: " + Reason(e.no_target_reason());
      break;
    case wire::FleetEvent::GOAL_ENDED:
      text += robot() + " " + Lower(wire::GoalOutcome::Status_Name(e.outcome()));
      break;
    case wire::FleetEvent::EPISODE_ENDED:
      text += " " + e.end_reason();
      [[fallthrough]];
    case wire::FleetEvent::COVERAGE: {
      char buf[64];
      std::snprintf(buf, sizeof buf, " step %u known share %.3f", e.step(), e.known_share());
      text += buf;
      break;
    }
    case wire::FleetEvent::TARGET_COVERAGE_SET: {
      char buf[48];
      std::snprintf(buf, sizeof buf, " %.3f", e.known_share());
      text += buf;
      break;
    }
    default:
      break;
  }
  if (!e.detail().empty()) text += "  (" + e.detail() + ")";
  std::printf("%s\n", text.c_str());
}

}  // namespace

void AddCtlCommands(CLI::App& ctl, CtlOptions& options) {
  ctl.description(
      "Operate a running vorexd: its status and event stream, pause, resume, stop, send the "
      "robots home, take a robot out of service and back, set the target coverage "
      "(the operator API, protocol version 2 over TCP)");
  ctl.add_option("--server", options.server, "The daemon, tcp://HOST:PORT or tls://HOST:PORT")
      ->capture_default_str();
  AddTlsFlags(ctl, options.tls, "an operator's (vorex keys operator)");
  ctl.add_option("--token", options.token,
                 "The operator token (vorexd --operator-token); not needed on loopback when the "
                 "server has none");
  ctl.add_flag("--json", options.json,
               "Machine-readable output: the status, each event and each answer as one JSON "
               "object per line (protobuf JSON, proto field names)");
  ctl.add_option("--timeout", options.timeout_s, "Seconds to wait for each answer")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  ctl.require_subcommand(1);
  ctl.fallthrough();
  const auto add = [&](const char* name, const char* help, CtlOptions::Verb verb) {
    CLI::App* sub = ctl.add_subcommand(name, help);
    sub->callback([&options, verb] { options.verb = verb; });
    return sub;
  };
  add("status", "Print a snapshot: the episode and every robot (pose, state, goal, last heard)",
      CtlOptions::Verb::kStatus);
  CLI::App* watch = add("watch", "Print every event as it happens, until the server goes away",
                        CtlOptions::Verb::kWatch);
  watch->add_option("--count", options.count, "Stop after this many events")
      ->check(CLI::PositiveNumber);
  add("pause", "Pause the episode: robots get no goals (reason paused) until resumed",
      CtlOptions::Verb::kPause);
  add("resume", "Resume a paused episode: its decision round goes on", CtlOptions::Verb::kResume);
  add("stop", "Stop the episode: robots are told (reason stopped), it is stored as stopped",
      CtlOptions::Verb::kStop);
  add("home", "Send every robot to its start pose; then it gets reason returned_home",
      CtlOptions::Verb::kHome);
  CLI::App* retire = add("retire", "Take a robot out of service: its cell goes to the others",
                         CtlOptions::Verb::kRetire);
  retire->add_option("ROBOT", options.robot, "The robot's name or id")->required();
  CLI::App* restore =
      add("restore", "Put a retired robot back in service", CtlOptions::Verb::kRestore);
  restore->add_option("ROBOT", options.robot, "The robot's name or id")->required();
  CLI::App* target = add("target",
                         "Set the running episode's target coverage: once the merged map's known "
                         "share reaches it, robots get reason done",
                         CtlOptions::Verb::kTarget);
  target->add_option("COVERAGE", options.target, "In (0, 1], e.g. 0.9")->required();
}

int RunCtl(const CtlOptions& options) {
  if (options.server.rfind("tcp://", 0) != 0 && options.server.rfind("tls://", 0) != 0) {
    throw UsageError("--server: \"" + options.server +
                     "\": vorex ctl speaks TCP, expected tcp://HOST:PORT or tls://HOST:PORT");
  }
  const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(options.timeout_s * 1000.0));
  std::unique_ptr<RobotLink> link;
  try {
    LinkOptions link_options;
    link_options.tls = options.tls;
    link = OpenLink(options.server, link_options);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--server: ") + e.what());
  } catch (const LinkError& e) {
    std::fprintf(stderr, "vorex ctl: cannot reach the server: %s\n", e.what());
    return 1;
  }
  try {
    wire::ClientMessage hello;
    wire::OperatorHello* h = hello.mutable_operator_hello();
    h->set_protocol_version(wire::kProtocolVersion);
    h->set_operator_token(options.token);
    h->set_client_name("vorex ctl");
    h->set_watch(options.verb == CtlOptions::Verb::kWatch);
    link->Send(hello);
    const wire::ServerMessage welcome = Next(*link, timeout, "operator welcome");
    if (welcome.has_error()) {
      const wire::Error& e = welcome.error();
      if (e.code() == wire::Error::BAD_TOKEN) {
        throw CtlError("the server refused the operator token: " + e.message());
      }
      throw CtlError("the server refused the operator: " + wire::Error::Code_Name(e.code()) + ": " +
                     e.message());
    }
    if (!welcome.has_operator_welcome()) {
      throw CtlError("the server did not answer as a version-2 server (no operator welcome)");
    }

    if (options.verb == CtlOptions::Verb::kStatus) {
      wire::ClientMessage request;
      request.mutable_status_request()->set_request_id(1);
      link->Send(request);
      for (;;) {
        const wire::ServerMessage m = Next(*link, timeout, "status");
        if (m.has_error()) throw CtlError("status: " + m.error().message());
        if (!m.has_status()) continue;
        if (options.json) {
          std::printf("%s\n", Json(m.status()).c_str());
        } else {
          PrintStatus(m.status());
        }
        break;
      }
    } else if (options.verb == CtlOptions::Verb::kWatch) {
      int seen = 0;
      std::fflush(stdout);
      for (;;) {
        std::optional<wire::ServerMessage> m;
        try {
          m = link->Receive(std::chrono::hours(24));
        } catch (const LinkError&) {
          std::fprintf(stderr, "vorex ctl: the server closed the connection\n");
          return options.count ? 1 : 0;
        }
        if (!m) continue;
        if (m->has_bye()) {
          std::fprintf(stderr, "vorex ctl: the server ended the session: %s\n",
                       m->bye().reason().c_str());
          return options.count ? 1 : 0;
        }
        if (m->has_error()) throw CtlError("watch: " + m->error().message());
        if (!m->has_event()) continue;
        if (options.json) {
          std::printf("%s\n", Json(m->event()).c_str());
        } else {
          PrintEvent(m->event());
        }
        std::fflush(stdout);
        if (options.count && ++seen >= *options.count) break;
      }
    } else {
      wire::ClientMessage message;
      wire::OperatorCommand* c = message.mutable_command();
      c->set_request_id(1);
      std::string name;
      switch (options.verb) {
        case CtlOptions::Verb::kPause:
          c->set_action(wire::OperatorCommand::PAUSE);
          name = "pause";
          break;
        case CtlOptions::Verb::kResume:
          c->set_action(wire::OperatorCommand::RESUME);
          name = "resume";
          break;
        case CtlOptions::Verb::kStop:
          c->set_action(wire::OperatorCommand::STOP);
          name = "stop";
          break;
        case CtlOptions::Verb::kHome:
          c->set_action(wire::OperatorCommand::RETURN_HOME);
          name = "home";
          break;
        case CtlOptions::Verb::kRetire:
          c->set_action(wire::OperatorCommand::RETIRE);
          c->set_robot(options.robot);
          name = "retire";
          break;
        case CtlOptions::Verb::kRestore:
          c->set_action(wire::OperatorCommand::RESTORE);
          c->set_robot(options.robot);
          name = "restore";
          break;
        case CtlOptions::Verb::kTarget:
          c->set_action(wire::OperatorCommand::SET_TARGET_COVERAGE);
          c->set_target_coverage(options.target);
          name = "target";
          break;
        default:
          throw UsageError("ctl: a command is needed (see vorex ctl --help)");
      }
      link->Send(message);
      for (;;) {
        const wire::ServerMessage m = Next(*link, timeout, "answer");
        if (m.has_error()) {
          if (options.json) std::printf("%s\n", Json(m.error()).c_str());
          throw CtlError(name + " refused: " + m.error().message());
        }
        if (!m.has_command_ack()) continue;
        if (options.json) {
          std::printf("%s\n", Json(m.command_ack()).c_str());
        } else {
          std::printf("%s\n", m.command_ack().message().c_str());
        }
        break;
      }
    }
    wire::ClientMessage bye;
    bye.mutable_bye()->set_reason("vorex ctl done");
    try {
      link->Send(bye);
    } catch (const LinkError&) {
      // already gone
    }
    link->Close();
    return 0;
  } catch (const CtlError& e) {
    std::fprintf(stderr, "vorex ctl: %s\n", e.what());
    return 1;
  } catch (const LinkError& e) {
    std::fprintf(stderr, "vorex ctl: %s\n", e.what());
    return 1;
  }
}

}  // namespace vorex
