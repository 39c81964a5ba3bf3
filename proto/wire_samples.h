#pragma once
// Sample messages for the wire tests: one of every message, with every field set to a value
// that is not its default.

#include <utility>
#include <vector>

#include "proto/vorex.pb.h"

namespace vorex::wire::testing {

inline ClientMessage SampleHello() {
  ClientMessage m;
  Hello* h = m.mutable_hello();
  h->set_protocol_version(1);
  h->set_fleet_token("s3cret");
  h->set_robot_name("robot0");
  RobotSpec* s = h->mutable_spec();
  s->set_radius(0.105);
  s->set_max_linear_speed(1.0);
  s->set_max_linear_accel(0.3);
  s->set_max_angular_speed(2.0);
  s->set_max_angular_accel(3.0);
  LidarSpec* l = s->mutable_lidar();
  l->set_beams(8);
  l->set_angle_min(-3.141592653589793);
  l->set_range_min(0.12);
  l->set_range_max(5.0);
  l->set_range_noise_stddev(0.01);
  Pose2* p = h->mutable_start_pose();
  p->set_x(1.5);
  p->set_y(-2.25);
  p->set_yaw(0.5);
  return m;
}

inline ClientMessage SampleObservation() {
  ClientMessage m;
  Observation* o = m.mutable_observation();
  o->set_robot_id(3);
  o->set_stamp_s(12.75);
  o->mutable_pose()->set_x(4.0);
  o->mutable_pose()->set_y(5.0);
  o->mutable_pose()->set_yaw(-1.0);
  LaserScan* s = o->mutable_scan();
  s->set_angle_min(-3.141592653589793);
  s->set_angle_increment(0.7853981633974483);
  s->set_range_min(0.12);
  s->set_range_max(5.0);
  for (float r : {0.5f, 1.0f, 5.0f, 0.0f, 2.5f, 3.25f, 4.0f, 0.125f}) s->add_ranges(r);
  return m;
}

inline ClientMessage SampleGoalRequest() {
  ClientMessage m;
  m.mutable_goal_request()->set_robot_id(1);
  m.mutable_goal_request()->set_stamp_s(2.5);
  return m;
}

inline ClientMessage SampleGoalOutcome() {
  ClientMessage m;
  GoalOutcome* o = m.mutable_goal_outcome();
  o->set_robot_id(2);
  o->set_status(GoalOutcome::BLOCKED);
  o->set_stamp_s(99.5);
  return m;
}

inline ClientMessage SampleClientBye() {
  ClientMessage m;
  m.mutable_bye()->set_reason("battery low");
  return m;
}

inline std::vector<ClientMessage> AllClientMessages() {
  return {SampleHello(), SampleObservation(), SampleGoalRequest(), SampleGoalOutcome(),
          SampleClientBye()};
}

inline ServerMessage SampleWelcome() {
  ServerMessage m;
  Welcome* w = m.mutable_welcome();
  w->set_robot_id(3);
  w->set_run_id(42);
  w->set_episode_id(7);
  w->set_protocol_version(1);
  MapGeometry* g = w->mutable_map();
  g->set_resolution(0.05);
  g->mutable_origin()->set_x(-10.0);
  g->mutable_origin()->set_y(-7.5);
  g->set_width(400);
  g->set_height(300);
  w->set_max_frame_bytes(65536);
  w->set_silence_timeout_s(10.0);
  return m;
}

inline ServerMessage SampleGoal() {
  ServerMessage m;
  Goal* g = m.mutable_goal();
  g->set_robot_id(3);
  g->set_step(5);
  g->mutable_target()->set_x(2.0);
  g->mutable_target()->set_y(3.0);
  g->mutable_target()->set_yaw(1.25);
  for (auto [x, y] : {std::pair{0.0, 0.0}, {4.0, 0.0}, {4.0, 4.0}, {0.0, 4.0}}) {
    Point2* v = g->add_cell();
    v->set_x(x);
    v->set_y(y);
  }
  return m;
}

inline ServerMessage SampleGoalWithoutTarget() {
  ServerMessage m;
  m.mutable_goal()->set_robot_id(1);
  m.mutable_goal()->set_step(9);
  return m;
}

inline ServerMessage SampleError() {
  ServerMessage m;
  m.mutable_error()->set_code(Error::BAD_VALUE);
  m.mutable_error()->set_message("observation.pose.x: is NaN");
  return m;
}

inline ServerMessage SampleServerBye() {
  ServerMessage m;
  m.mutable_bye()->set_reason("shutting down");
  return m;
}

inline std::vector<ServerMessage> AllServerMessages() {
  return {SampleWelcome(), SampleGoal(), SampleGoalWithoutTarget(), SampleError(),
          SampleServerBye()};
}

}  // namespace vorex::wire::testing
