#include "cli/episodes.h"

#include "server/coordinator.h"

namespace vorex {

EpisodeResult RunInProcess(const World& world, const std::string& strategy,
                           const EpisodeConfig& config) {
  CoordinatorConfig coordinator_config;
  coordinator_config.map_geometry = world.geometry();
  coordinator_config.strategy = strategy;
  coordinator_config.seed = config.seed;
  coordinator_config.inflation.robot_radius = config.spec.radius;
  Coordinator coordinator(coordinator_config);
  return RunEpisode(world, config, coordinator);
}

nlohmann::json EpisodeJson(const EpisodeResult& r, const std::string& strategy,
                           const EpisodeConfig& config) {
  return {
      {"world", r.world},
      {"strategy", strategy},
      {"robots", r.robots},
      {"seed", r.seed},
      {"schedule", std::string(ToString(config.schedule))},
      {"steps", r.steps},
      {"time_s", r.time_s},
      {"coverage", r.coverage},
      {"overlap", r.overlap},
      {"path_m", r.path_m},
      {"success", r.success},
      {"end", std::string(ToString(r.end))},
      {"scans", r.scans},
      {"wall_s", r.wall_s},
  };
}

}  // namespace vorex
