// Uses the installed vcore::octomap adapter on an empty tree.
#include <vcore/map/octomap_map.hpp>

#include <cstdio>

int main() {
  auto tree = std::make_shared<octomap::OcTree>(0.1);
  tree->updateNode(octomap::point3d(1.0f, 0.0f, 1.0f), true);
  vcore::map::OctoMapMap map(tree, 0.0);
  const bool ok = map.is_occupied(vcore::Vec3(1.0, 0.0, 1.0)) && map.is_unknown(vcore::Vec3(5.0, 5.0, 1.0));
  std::printf("consumer_octomap: %s\n", ok ? "ok" : "wrong states");
  return ok ? 0 : 1;
}
