#include "vcore/map/octomap_map.hpp"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "../dda.hpp"
#include "vcore/core/error.hpp"

namespace vcore::map {

namespace {

constexpr int kTreeMaxVal = 32768;  // octomap key of coordinate 0 (16-level tree)
constexpr int kKeySpan = 65536;

/// True when an occupied leaf cell whose centre is within sqrt(r2) cells of
/// cell c lies under `node` (key range [lo, lo + size) per axis).
bool occupied_near(const octomap::OcTree& t, const octomap::OcTreeNode* node, const int lo[3], int size,
                   const int c[3], double r2) {
  double d2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    const int q = std::clamp(c[a], lo[a], lo[a] + size - 1);
    d2 += double(q - c[a]) * double(q - c[a]);
  }
  if (d2 > r2) return false;
  if (!t.isNodeOccupied(node)) return false;  // inner nodes hold the max of their children
  if (!t.nodeHasChildren(node)) return true;
  const int half = size / 2;
  for (unsigned i = 0; i < 8; ++i) {
    if (!t.nodeChildExists(node, i)) continue;
    const int clo[3] = {lo[0] + ((i & 1) ? half : 0), lo[1] + ((i & 2) ? half : 0), lo[2] + ((i & 4) ? half : 0)};
    if (occupied_near(t, t.getNodeChild(node, i), clo, half, c, r2)) return true;
  }
  return false;
}

}  // namespace

OctoMapMap::OctoMapMap(std::shared_ptr<octomap::OcTree> tree, double inflation)
    : tree_(std::move(tree)), inflation_(inflation) {
  if (!tree_) throw InvalidArgument("OctoMapMap: tree must not be null");
  require(std::isfinite(inflation) && inflation >= 0.0, "OctoMapMap.inflation", inflation,
          "must be finite and >= 0");
  if (tree_->getTreeDepth() != 16)
    throw InvalidArgument("OctoMapMap: only 16-level OcTrees are supported");
  resolution_ = tree_->getResolution();
  reach2_ = (inflation_ / resolution_) * (inflation_ / resolution_) + 1e-9;
  reach_ = static_cast<int>(std::floor(inflation_ / resolution_ + 1e-9));
  refresh();
}

void OctoMapMap::refresh() {
  tree_->updateInnerOccupancy();
  bounds_ = Box3();
  for (int a = 0; a < 3; ++a) {
    key_min_[a] = 0;
    key_max_[a] = -1;
  }
  if (tree_->getRoot() == nullptr || tree_->size() == 0) return;
  double lo[3], hi[3];
  tree_->getMetricMin(lo[0], lo[1], lo[2]);
  tree_->getMetricMax(hi[0], hi[1], hi[2]);
  for (int a = 0; a < 3; ++a) {
    key_min_[a] = std::max(0, int(tree_->coordToKey(lo[a] + 0.5 * resolution_)) - reach_);
    key_max_[a] = std::min(kKeySpan - 1, int(tree_->coordToKey(hi[a] - 0.5 * resolution_)) + reach_);
    bounds_.min()[a] = (key_min_[a] - kTreeMaxVal) * resolution_;
    bounds_.max()[a] = (key_max_[a] + 1 - kTreeMaxVal) * resolution_;
  }
}

bool OctoMapMap::key_of(const Vec3& p, Key& key) const {
  const double f = 1.0 / resolution_;
  for (int a = 0; a < 3; ++a) {
    const double g = std::floor(p[a] * f);
    if (!(g >= double(key_min_[a] - kTreeMaxVal) && g <= double(key_max_[a] - kTreeMaxVal))) return false;
    key.k[a] = static_cast<int>(g) + kTreeMaxVal;
  }
  return true;
}

CellState OctoMapMap::raw_state_key(const Key& key) const {
  const octomap::OcTreeKey k(static_cast<octomap::key_type>(key.k[0]), static_cast<octomap::key_type>(key.k[1]),
                             static_cast<octomap::key_type>(key.k[2]));
  const octomap::OcTreeNode* n = tree_->search(k);
  if (n == nullptr) return CellState::kUnknown;
  return tree_->isNodeOccupied(n) ? CellState::kOccupied : CellState::kFree;
}

CellState OctoMapMap::state_key(const Key& key) const {
  if (reach_ >= 1) {
    const octomap::OcTreeNode* root = tree_->getRoot();
    static constexpr int kZero[3] = {0, 0, 0};
    if (root && occupied_near(*tree_, root, kZero, kKeySpan, key.k, reach2_)) return CellState::kOccupied;
  }
  return raw_state_key(key);
}

CellState OctoMapMap::state(const Vec3& p) const {
  Key k;
  return key_of(p, k) ? state_key(k) : CellState::kUnknown;
}

CellState OctoMapMap::raw_state(const Vec3& p) const {
  Key k;
  return key_of(p, k) ? raw_state_key(k) : CellState::kUnknown;
}

RayHit OctoMapMap::raycast(const Vec3& from, const Vec3& to, bool unknown_is_free) const {
  RayHit r;
  r.point = to;
  r.distance = (to - from).norm();
  if (!from.allFinite() || !to.allFinite()) {
    r.hit = true;
    r.state = CellState::kUnknown;
    r.point = from;
    r.distance = 0.0;
    return r;
  }
  const double f = 1.0 / resolution_;
  const Vec3 kmin(key_min_[0] - kTreeMaxVal, key_min_[1] - kTreeMaxVal, key_min_[2] - kTreeMaxVal);
  const Eigen::Vector3i dims(key_max_[0] - key_min_[0] + 1, key_max_[1] - key_min_[1] + 1,
                             key_max_[2] - key_min_[2] + 1);
  const Vec3 g0 = from * f - kmin, g1 = to * f - kmin;
  detail::Clip clip;
  const bool inside = dims.minCoeff() > 0 && detail::clip_segment(g0, g1, dims.cast<double>(), clip);
  if (!unknown_is_free && (!inside || clip.t0 > 0.0)) {
    r.hit = true;
    r.state = CellState::kUnknown;
    r.point = from;
    r.distance = 0.0;
    return r;
  }
  if (!inside) return r;
  Key hit_key{};
  CellState hit_state = CellState::kFree;
  const bool through = detail::walk_cells(g0, g1, clip, dims, [&](const Eigen::Vector3i& c, bool) {
    const Key k{{key_min_[0] + c[0], key_min_[1] + c[1], key_min_[2] + c[2]}};
    const CellState s = state_key(k);
    if (s == CellState::kFree || (unknown_is_free && s == CellState::kUnknown)) return true;
    hit_key = k;
    hit_state = s;
    return false;
  });
  if (!through) {
    r.hit = true;
    r.state = hit_state;
    for (int a = 0; a < 3; ++a) r.point[a] = (hit_key.k[a] - kTreeMaxVal + 0.5) * resolution_;
    r.distance = (r.point - from).norm();
    return r;
  }
  if (!unknown_is_free && clip.t1 < 1.0) {
    // Leaves the map before `to`: the cell just outside is unknown.
    const Vec3 d = to - from;
    const Vec3 q = from + clip.t1 * d + d.normalized() * (1e-6 * resolution_);
    r.hit = true;
    r.state = CellState::kUnknown;
    for (int a = 0; a < 3; ++a) r.point[a] = (std::floor(q[a] * f) + 0.5) * resolution_;
    r.distance = (r.point - from).norm();
  }
  return r;
}

OctoMapMap OctoMapMap::load(const std::string& path, double inflation) {
  // The header is parsed here, then OcTree::readBinaryData / readData read
  // the nodes: OctoMap's own readers print progress to stderr, and the
  // library prints nothing.
  std::ifstream in(path, std::ios::in | std::ios::binary);
  if (!in) throw BackendError("OctoMap", "cannot open map file '" + path + "'");
  const auto fail = [&](const std::string& why) {
    return BackendError("OctoMap", "cannot read octree file '" + path + "': " + why);
  };
  std::string line;
  std::getline(in, line);
  bool binary;
  if (line.rfind("# Octomap OcTree binary file", 0) == 0)
    binary = true;
  else if (line.rfind("# Octomap OcTree file", 0) == 0)
    binary = false;
  else
    throw fail("not an OctoMap .bt or .ot file (first line '" + line.substr(0, 60) + "')");
  std::string id;
  double res = 0.0;
  bool data = false;
  while (!data && std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string token;
    ls >> token;
    if (token == "id") ls >> id;
    else if (token == "res") ls >> res;
    else if (token == "data") data = true;
    // "size" and unknown tokens are skipped, as OctoMap does.
  }
  if (!data) throw fail("header without 'data' line (legacy or truncated file)");
  if (id != "OcTree") throw fail("holds a '" + id + "', not an OcTree");
  if (!(res > 0.0) || !std::isfinite(res)) throw fail("resolution " + vcore::detail::to_text(res) + " is not > 0");
  std::shared_ptr<octomap::OcTree> tree;
  try {
    tree = std::make_shared<octomap::OcTree>(res);
    if (binary)
      tree->readBinaryData(in);
    else
      tree->readData(in);
  } catch (const std::exception& e) {
    throw fail(std::string("OctoMap threw: ") + e.what());
  }
  if (in.bad() || (in.fail() && !in.eof())) throw fail("truncated or corrupt node data");
  return OctoMapMap(std::move(tree), inflation);
}

}  // namespace vcore::map
