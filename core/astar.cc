#include "core/astar.h"

#include <sys/mman.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <mutex>
#include <numbers>
#include <type_traits>

#include "core/grid_search.h"

namespace vorex {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

using grid_search::kDeadlineCheckInterval;
using grid_search::kEightNeighbours;
using grid_search::Key;
using grid_search::MoveModel;

// Octile distance between two cells [cells]: the shortest 8-connected path on an empty grid.
double Octile(int dx, int dy) {
  dx = std::abs(dx);
  dy = std::abs(dy);
  return std::max(dx, dy) + (std::numbers::sqrt2 - 1.0) * std::min(dx, dy);
}

// An open-list entry. "key" is f for A* and g for Dijkstra, as grid_search::Key quantises it;
// ties go to the smaller "tie" (the heuristic part: the entry nearer the goal), then to the
// smaller cell index, so the order never depends on the heap. Without the quantisation,
// rounding noise decides among the many equal-f cells of an open grid and A* expands all of
// them.
struct OpenEntry {
  int64_t key;
  float tie;
  int32_t index;
};
// std::push_heap / pop_heap keep the greatest element first: "greater" means expanded sooner.
bool ExpandsLater(const OpenEntry& a, const OpenEntry& b) {
  if (a.key != b.key) return a.key > b.key;
  if (a.tie != b.tie) return a.tie > b.tie;
  return a.index > b.index;
}

// Search state reused across calls on one thread, so that a search costs O(cells it touches)
// instead of allocating and clearing O(grid) memory (fresh pages are expensive). A cell's g and
// parent are valid only when its stamp belongs to the current search.
class Workspace {
 public:
  static Workspace& ForThisThread() {
    thread_local Workspace workspace;
    return workspace;
  }

  // Starts a search over "n" cells: every cell becomes unseen.
  void Begin(int64_t n) {
    if (static_cast<int64_t>(node_.size()) < n) {
      node_.assign(static_cast<size_t>(n), Node{});
      generation_ = 0;
    }
    if (generation_ >= std::numeric_limits<uint32_t>::max() / 2 - 1) {
      std::fill(node_.begin(), node_.end(), Node{});
      generation_ = 0;
    }
    ++generation_;
  }

  bool Closed(int64_t i) const { return node_[i].stamp == 2 * generation_ + 1; }
  void Close(int64_t i) { node_[i].stamp = 2 * generation_ + 1; }
  // g [m] of a cell seen in this search, +infinity otherwise.
  double G(int64_t i) const { return node_[i].stamp >= 2 * generation_ ? node_[i].g : kInfinity; }
  void Open(int64_t i, double g, int32_t parent) { node_[i] = {g, parent, 2 * generation_}; }
  int32_t Parent(int64_t i) const { return node_[i].parent; }

 private:
  // One record per cell, so that a relaxation touches one cache line.
  struct Node {
    double g = 0.0;  // [m]
    int32_t parent = -1;
    uint32_t stamp = 0;  // 2 * generation: open in that search, 2 * generation + 1: closed
  };
  std::vector<Node> node_;
  uint32_t generation_ = 0;
};

// The open list of the Dijkstra distance field, popping entries in exactly the order of the
// binary heap PlanPath uses (smallest key, then smallest index; "tie" is 0 in Dijkstra) but
// cheaper: entries are kept in a ring of buckets each "width" keys wide, narrower than the
// cheapest step, so that no entry pushed while a bucket is being emptied falls into that
// bucket. A bucket is sorted once when it becomes the current one and then read in order.
// Reused across calls on one thread.
class BucketQueue {
 public:
  static BucketQueue& ForThisThread() {
    thread_local BucketQueue queue;
    return queue;
  }

  // Starts empty for steps whose keys lie in ["min_step_key", "max_step_key"] (>= 0).
  void Begin(int64_t min_step_key, int64_t max_step_key) {
    // Key(g + step) >= Key(g) + Key(step) - 1, so a width of Key(min_step) - 2 keeps every
    // push at least one bucket ahead of the entry being expanded.
    width_ = std::max<int64_t>(1, min_step_key - 2);
    const size_t rings = static_cast<size_t>((max_step_key + 2) / width_ + 2);
    // Guard against degenerate weights: then one bucket holds everything and is a heap.
    heap_mode_ = min_step_key < 3 || rings > 4096;
    buckets_.resize(heap_mode_ ? 1 : rings);
    for (auto& b : buckets_) b.clear();
    current_ = 0;
    head_ = 0;
    size_ = 0;
    sorted_ = false;
  }
  bool Empty() const { return size_ == 0; }
  void Push(OpenEntry e) {
    ++size_;
    if (heap_mode_) {
      buckets_[0].push_back(e);
      std::push_heap(buckets_[0].begin(), buckets_[0].end(), ExpandsLater);
      return;
    }
    const int64_t b = e.key / width_;
    assert(!sorted_ || b > current_);
    buckets_[static_cast<size_t>(b) % buckets_.size()].push_back(e);
  }
  // The entry that expands first. Not empty.
  OpenEntry Pop() {
    assert(size_ > 0);
    if (heap_mode_) {
      --size_;
      std::vector<OpenEntry>& h = buckets_[0];
      std::pop_heap(h.begin(), h.end(), ExpandsLater);
      const OpenEntry e = h.back();
      h.pop_back();
      return e;
    }
    const OpenEntry e = Top();
    ++head_;
    --size_;
    return e;
  }
  // The entry Pop() would return, left in the queue. Not empty.
  OpenEntry Top() {
    assert(size_ > 0);
    if (heap_mode_) return buckets_[0].front();
    for (;;) {
      std::vector<OpenEntry>& b = buckets_[static_cast<size_t>(current_) % buckets_.size()];
      if (!sorted_) {
        std::sort(b.begin(), b.end(),
                  [](const OpenEntry& x, const OpenEntry& y) { return ExpandsLater(y, x); });
        sorted_ = true;
        head_ = 0;
      }
      if (head_ < b.size()) return b[head_];
      b.clear();
      ++current_;
      sorted_ = false;
    }
  }

 private:
  std::vector<std::vector<OpenEntry>> buckets_;
  int64_t width_ = 1;    // [keys]
  int64_t current_ = 0;  // bucket being emptied, as key / width_
  size_t head_ = 0;      // next entry of the current bucket
  size_t size_ = 0;      // entries not yet popped
  bool sorted_ = false;  // the current bucket is sorted
  bool heap_mode_ = false;
};

// PlanPath's open list: a binary heap that pops entries in exactly ExpandsLater's order
// (smallest key, then smallest tie, then smallest index) but compares them as one 128-bit
// unsigned integer: the key (>= 0) above the tie's float bits (>= 0, so they order as the
// floats do) above the index (>= 0). The sift moves a hole instead of swapping. Reused across
// calls on one thread.
class PlanQueue {
 public:
  static PlanQueue& ForThisThread() {
    thread_local PlanQueue queue;
    return queue;
  }

  void Clear() { heap_.clear(); }
  bool Empty() const { return heap_.empty(); }
  // "key" >= 0, "tie" >= 0 (not NaN), "index" >= 0.
  void Push(int64_t key, float tie, int32_t index) {
    assert(key >= 0 && tie >= 0.0f && index >= 0);
    const Packed v = Pack(key, tie, index);
    size_t i = heap_.size();
    heap_.push_back(v);
    Packed* const h = heap_.data();
    while (i > 0) {
      const size_t parent = (i - 1) / 2;
      if (!(v < h[parent])) break;
      h[i] = h[parent];
      i = parent;
    }
    h[i] = v;
  }
  // The index of the entry that expands first, removed. Not empty.
  int32_t Pop() {
    assert(!heap_.empty());
    Packed* const h = heap_.data();
    const Packed top = h[0];
    const Packed last = heap_.back();
    heap_.pop_back();
    const size_t n = heap_.size();
    if (n > 0) {
      // Floyd's sift: the hole goes down to a leaf along the smaller children, then "last"
      // rises from there (it is usually one of the largest, so it rises little).
      size_t i = 0;
      size_t child = 1;
      while (child + 1 < n) {
        child += static_cast<size_t>(h[child + 1] < h[child]);
        h[i] = h[child];
        i = child;
        child = 2 * i + 1;
      }
      if (child < n) {
        h[i] = h[child];
        i = child;
      }
      while (i > 0) {
        const size_t parent = (i - 1) / 2;
        if (!(last < h[parent])) break;
        h[i] = h[parent];
        i = parent;
      }
      h[i] = last;
    }
    return static_cast<int32_t>(static_cast<uint32_t>(top));
  }

 private:
  __extension__ typedef unsigned __int128 Packed;
  static Packed Pack(int64_t key, float tie, int32_t index) {
    uint32_t tie_bits;
    std::memcpy(&tie_bits, &tie, sizeof(tie_bits));
    return (static_cast<Packed>(static_cast<uint64_t>(key)) << 64) |
           (static_cast<Packed>(tie_bits) << 32) | static_cast<uint32_t>(index);
  }
  std::vector<Packed> heap_;
};

// "n" elements of trivially copyable "T", all bits zero, in anonymous pages the system maps
// only as they are first touched: a buffer sized for the whole grid costs the memory of the
// cells a search reaches. Empty after construction; Reset(n) gives a fresh zeroed buffer.
template <typename T>
class ZeroedArray {
  static_assert(std::is_trivially_copyable_v<T>);

 public:
  ZeroedArray() = default;
  ZeroedArray(const ZeroedArray&) = delete;
  ZeroedArray& operator=(const ZeroedArray&) = delete;
  ~ZeroedArray() { Release(); }

  void Reset(size_t n) {
    Release();
    if (n == 0) return;
    void* p =
        ::mmap(nullptr, n * sizeof(T), PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    data_ = static_cast<T*>(p);
    size_ = n;
  }
  size_t size() const { return size_; }
  T* data() { return data_; }
  T& operator[](int64_t i) { return data_[i]; }
  const T& operator[](int64_t i) const { return data_[i]; }

 private:
  void Release() {
    if (data_ != nullptr) ::munmap(data_, size_ * sizeof(T));
    data_ = nullptr;
    size_ = 0;
  }
  T* data_ = nullptr;
  size_t size_ = 0;
};

double CellPathLength(const std::vector<Cell>& cells, double resolution) {
  double length = 0.0;
  for (size_t i = 1; i < cells.size(); ++i) {
    const bool diagonal = cells[i].x != cells[i - 1].x && cells[i].y != cells[i - 1].y;
    length += grid_search::MoveLength(resolution, diagonal);
  }
  return length;
}

}  // namespace

namespace {

// Connected's per-thread marks: cell i belongs to fill k (0, 1) of the current call when
// mark[i] == base + k; older calls' marks are below "base", so nothing is cleared between calls.
struct ConnectedMarks {
  std::vector<uint32_t> mark;
  uint32_t base = 1;

  // Starts a call on a grid of "n" cells; returns the call's base.
  uint32_t Begin(size_t n) {
    if (mark.size() < n || base > std::numeric_limits<uint32_t>::max() - 4) {
      mark.assign(std::max(mark.size(), n), 0);
      base = 1;
    } else {
      base += 2;
    }
    return base;
  }
};

}  // namespace

bool Connected(const Costmap& costmap, Cell start, Cell goal, const PlanOptions& options) {
  const GridGeometry& geometry = costmap.geometry();
  if (!geometry.Contains(start) || !geometry.Contains(goal)) return false;
  const std::array<float, 256> weight = grid_search::StepWeights(options);
  const uint8_t* cost = costmap.data().data();
  const auto enterable = [&](int64_t i) { return weight[cost[i]] >= 0.0f; };
  const int64_t s = geometry.IndexOf(start);
  const int64_t t = geometry.IndexOf(goal);
  if (!enterable(s) || !enterable(t)) return false;
  if (s == t) return true;
  thread_local ConnectedMarks marks;
  const uint32_t base = marks.Begin(static_cast<size_t>(geometry.cell_count()));
  uint32_t* mark = marks.mark.data();
  std::array<std::vector<int64_t>, 2> queue = {std::vector<int64_t>{s}, std::vector<int64_t>{t}};
  std::array<size_t, 2> head = {0, 0};
  mark[s] = base;
  mark[t] = base + 1;
  const int w = geometry.width();
  const int h = geometry.height();
  for (;;) {
    for (int side = 0; side < 2; ++side) {
      std::vector<int64_t>& q = queue[side];
      if (head[side] == q.size()) return false;  // its component is filled, the other not met
      const int64_t i = q[head[side]++];
      const int x = static_cast<int>(i % w);
      const int y = static_cast<int>(i / w);
      for (const grid_search::Offset d : grid_search::kFourNeighbours) {
        const int nx = x + d.dx;
        const int ny = y + d.dy;
        if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
        const int64_t j = int64_t{ny} * w + nx;
        if (mark[j] == base + 1 - side) return true;
        if (mark[j] == base + side || !enterable(j)) continue;
        mark[j] = base + static_cast<uint32_t>(side);
        q.push_back(j);
      }
    }
  }
}

PlanResult PlanPath(const Costmap& costmap, Cell start, Cell goal, const PlanOptions& options) {
  PlanResult result;
  if (!costmap.IsTraversable(start, options.allow_unknown)) {
    result.status = PlanStatus::kStartBlocked;
    return result;
  }
  if (!costmap.IsTraversable(goal, options.allow_unknown)) {
    result.status = PlanStatus::kGoalBlocked;
    return result;
  }
  if (start == goal) {
    result.status = PlanStatus::kFound;
    result.cells = {start};
    return result;
  }

  const GridGeometry& geometry = costmap.geometry();
  const int width = geometry.width();
  const double resolution = geometry.resolution();
  assert(geometry.cell_count() <= std::numeric_limits<int32_t>::max());
  const MoveModel moves(costmap, options);
  Workspace& ws = Workspace::ForThisThread();
  ws.Begin(geometry.cell_count());
  PlanQueue& open = PlanQueue::ForThisThread();
  open.Clear();
  const int64_t start_index = geometry.IndexOf(start);
  const int64_t goal_index = geometry.IndexOf(goal);

  const double h0 = resolution * Octile(goal.x - start.x, goal.y - start.y);
  ws.Open(start_index, 0.0, -1);
  open.Push(Key(h0), static_cast<float>(h0), static_cast<int32_t>(start_index));
  int64_t expansions = 0;
  bool reached = false;
  while (!open.Empty()) {
    const int64_t i = open.Pop();
    if (ws.Closed(i)) continue;
    if (expansions++ % kDeadlineCheckInterval == 0 && options.deadline.Expired()) {
      result.status = PlanStatus::kDeadline;
      return result;
    }
    if (i == goal_index) {
      reached = true;
      break;
    }
    ws.Close(i);
    const int x = static_cast<int>(i % width);
    const int y = static_cast<int>(i / width);
    const double g_here = ws.G(i);
    moves.ForEachMove(x, y, i, [&](int64_t next, int k, double step) {
      if (ws.Closed(next)) return;
      const double g_next = g_here + step;
      if (g_next >= ws.G(next)) return;
      ws.Open(next, g_next, static_cast<int32_t>(i));
      const double h = resolution * Octile(goal.x - x - kEightNeighbours[k].dx,
                                           goal.y - y - kEightNeighbours[k].dy);
      open.Push(Key(g_next + h), static_cast<float>(h), static_cast<int32_t>(next));
    });
  }
  if (!reached) {
    result.status = PlanStatus::kNoPath;
    return result;
  }

  for (int64_t i = goal_index; i >= 0; i = ws.Parent(i)) result.cells.push_back(geometry.CellAt(i));
  std::reverse(result.cells.begin(), result.cells.end());
  assert(result.cells.front() == start);
  result.status = PlanStatus::kFound;
  result.length_m = CellPathLength(result.cells, resolution);
  result.cost_m = ws.G(goal_index);
  return result;
}

bool DistanceField::Reachable(Cell c) const { return geometry.Contains(c) && std::isfinite(At(c)); }

DistanceField ComputeDistanceField(const Costmap& costmap, Cell source,
                                   const PlanOptions& options) {
  const GridGeometry& geometry = costmap.geometry();
  DistanceField field;
  field.geometry = geometry;
  field.cost.assign(static_cast<size_t>(geometry.cell_count()),
                    std::numeric_limits<float>::infinity());
  if (!costmap.IsTraversable(source, options.allow_unknown)) return field;

  const int width = geometry.width();
  assert(geometry.cell_count() <= std::numeric_limits<int32_t>::max());
  const MoveModel moves(costmap, options);
  Workspace& ws = Workspace::ForThisThread();
  ws.Begin(geometry.cell_count());
  BucketQueue& open = BucketQueue::ForThisThread();
  open.Begin(Key(moves.min_step()), Key(moves.max_step()));
  const int64_t source_index = geometry.IndexOf(source);
  ws.Open(source_index, 0.0, -1);
  open.Push({0, 0.0f, static_cast<int32_t>(source_index)});
  int64_t expansions = 0;
  while (!open.Empty()) {
    const int64_t i = open.Pop().index;
    if (ws.Closed(i)) continue;
    if (expansions++ % kDeadlineCheckInterval == 0 && options.deadline.Expired()) {
      field.complete = false;
      break;
    }
    ws.Close(i);
    const double g_here = ws.G(i);
    field.cost[i] = static_cast<float>(g_here);
    const int x = static_cast<int>(i % width);
    const int y = static_cast<int>(i / width);
    moves.ForEachMove(
        x, y, i, [&](int64_t next, int, double step) __attribute__((always_inline)) {
          if (ws.Closed(next)) return;
          const double g_next = g_here + step;
          if (g_next >= ws.G(next)) return;
          ws.Open(next, g_next, static_cast<int32_t>(i));
          open.Push({Key(g_next), 0.0f, static_cast<int32_t>(next)});
        });
  }
  return field;
}

// The state of one lazy search: per cell its g [m] and a stamp saying whether the cell is open
// or closed in the current generation, and a mark saying whether the flood fill reached it.
struct LazyDistanceField::Search {
  struct Node {
    double g = 0.0;      // [m], valid once open
    uint32_t stamp = 0;  // 2 * generation: open, + 1: closed
  };
  ZeroedArray<Node> node;
  ZeroedArray<uint32_t> filled_in;  // per cell, generation: reached by the flood fill
  uint32_t generation = 0;
  BucketQueue open;
  std::vector<int32_t> fill;     // the flood fill's queue
  std::vector<int32_t> settled;  // the closed cells, in settling order
  GridGeometry geometry;
  std::optional<MoveModel> moves;
  std::array<float, 256> weight{};
  const uint8_t* cost = nullptr;
  int64_t source = -1;   // row-major; -1 when the source is blocked
  bool filled = false;   // the flood fill ran (or "components" answers for it)
  bool drained = false;  // the search settled every reachable cell
  // When set, Reachable() reads the source's component from it instead of filling.
  const TraversableComponents* components = nullptr;
  uint32_t source_component = 0;

  // [bytes] the buffers hold (their address space; only touched pages are resident).
  size_t bytes() const { return node.size() * (sizeof(Node) + sizeof(uint32_t)); }

  // The process-wide pool: a field's buffers go back to it when the field dies, whichever
  // thread made the field.
  struct Pool {
    std::mutex mutex;
    std::vector<std::unique_ptr<Search>> searches;
    size_t bytes = 0;
  };
  static Pool& ThePool() {
    static Pool pool;
    return pool;
  }
  // A pooled search with buffers for at least "n" cells if there is one, else any pooled one,
  // else a new one.
  static std::unique_ptr<Search> Take(int64_t n) {
    Pool& pool = ThePool();
    std::lock_guard lock(pool.mutex);
    if (pool.searches.empty()) return std::make_unique<Search>();
    size_t pick = pool.searches.size() - 1;
    for (size_t k = pool.searches.size(); k-- > 0;) {
      if (static_cast<int64_t>(pool.searches[k]->node.size()) >= n) {
        pick = k;
        break;
      }
    }
    std::unique_ptr<Search> s = std::move(pool.searches[pick]);
    pool.searches.erase(pool.searches.begin() + static_cast<long>(pick));
    pool.bytes -= s->bytes();
    return s;
  }
  static void Give(std::unique_ptr<Search> s) {
    s->moves.reset();
    s->components = nullptr;
    Pool& pool = ThePool();
    std::lock_guard lock(pool.mutex);
    if (pool.bytes + s->bytes() > kPooledBytes) return;  // freed here
    pool.bytes += s->bytes();
    pool.searches.push_back(std::move(s));
  }

  // Every cell becomes unknown to this generation.
  void Begin(int64_t n) {
    if (static_cast<int64_t>(node.size()) < n ||
        generation >= std::numeric_limits<uint32_t>::max() / 2 - 1) {
      node.Reset(static_cast<size_t>(n));
      filled_in.Reset(static_cast<size_t>(n));
      generation = 0;
    }
    ++generation;
  }
  bool Closed(int64_t i) const { return node[i].stamp == 2 * generation + 1; }
  double G(int64_t i) const { return node[i].stamp >= 2 * generation ? node[i].g : kInfinity; }

  // The cells the search can settle: the source's component of enterable cells, 4-connected
  // (a diagonal move needs both orthogonal cells it passes, so it joins no other component).
  // A plain breadth-first fill over a compact per-cell mark (the set, not the order, matters).
  void Fill() {
    filled = true;
    if (source < 0) return;
    const int width = geometry.width(), height = geometry.height();
    uint32_t* const mark = filled_in.data();
    const uint32_t g = generation;
    fill.clear();
    mark[source] = g;
    fill.push_back(static_cast<int32_t>(source));
    const auto visit = [&](int32_t j) {
      if (mark[j] != g && weight[cost[j]] >= 0.0f) {
        mark[j] = g;
        fill.push_back(j);
      }
    };
    for (size_t head = 0; head < fill.size(); ++head) {
      const int32_t i = fill[head];
      const int x = i % width, y = i / width;
      if (x + 1 < width) visit(i + 1);
      if (y + 1 < height) visit(i + width);
      if (x > 0) visit(i - 1);
      if (y > 0) visit(i - width);
    }
  }
  // Whether in-grid cell "i" has a finite cost: from the flood fill, or once the search is
  // drained from the search itself; else the flood fill runs first.
  bool Reachable(int64_t i) {
    if (source < 0) return false;
    if (components != nullptr)
      return components->ComponentOf(geometry.CellAt(i)) == source_component;
    if (drained) return Closed(i);
    if (!filled) Fill();
    return filled_in[i] == generation;
  }

  // Settles the next cell, as one iteration of ComputeDistanceField's loop; false (and
  // "drained") when none is left.
  bool SettleNext() {
    const int width = geometry.width();
    while (!open.Empty()) {
      const int64_t i = open.Pop().index;
      if (Closed(i)) continue;
      node[i].stamp = 2 * generation + 1;
      settled.push_back(static_cast<int32_t>(i));
      const double g_here = node[i].g;
      const int x = static_cast<int>(i % width);
      const int y = static_cast<int>(i / width);
      moves->ForEachMove(
          x, y, i, [&](int64_t next, int, double step) __attribute__((always_inline)) {
            if (Closed(next)) return;
            const double g_next = g_here + step;
            if (g_next >= G(next)) return;
            node[next].g = g_next;
            node[next].stamp = 2 * generation;
            open.Push({Key(g_next), 0.0f, static_cast<int32_t>(next)});
          });
      return true;
    }
    drained = true;
    return false;
  }
  // Settles cells while the next one's key is below "bound_key".
  void GrowTo(int64_t bound_key) {
    while (!open.Empty()) {
      const OpenEntry top = open.Top();
      if (Closed(top.index)) {
        open.Pop();
        continue;
      }
      if (top.key >= bound_key) return;
      SettleNext();
    }
    drained = true;
  }
};

TraversableComponents::TraversableComponents(const Costmap& costmap, const PlanOptions& options)
    : geometry_(costmap.geometry()),
      weight_(grid_search::StepWeights(options)),
      cost_(costmap.data().data()) {
  const size_t n = static_cast<size_t>(geometry_.cell_count());
  if (n == 0) return;
  void* p = ::mmap(nullptr, n * sizeof(uint32_t), PROT_READ | PROT_WRITE,
                   MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) throw std::bad_alloc();
  labels_ = static_cast<uint32_t*>(p);
}

TraversableComponents::~TraversableComponents() {
  if (labels_ != nullptr) {
    ::munmap(labels_, static_cast<size_t>(geometry_.cell_count()) * sizeof(uint32_t));
  }
}

void TraversableComponents::Reset(const Costmap& costmap) {
  assert(costmap.geometry() == geometry_);
  cost_ = costmap.data().data();
  if (labels_ != nullptr) {
    const size_t n = static_cast<size_t>(geometry_.cell_count());
    if (labelled_.size() > n / 8) {
      std::memset(labels_, 0, n * sizeof(uint32_t));
    } else {
      for (const int32_t i : labelled_) labels_[i] = 0;
    }
  }
  labelled_.clear();
  next_label_ = 1;
}

uint32_t TraversableComponents::Label(Cell source) {
  const int64_t s = geometry_.IndexOf(source);
  if (labels_[s] != 0) return labels_[s];
  if (weight_[cost_[s]] < 0.0f) return 0;
  const uint32_t label = next_label_++;
  labels_[s] = label;
  queue_.assign(1, static_cast<int32_t>(s));
  grid_search::FloodFill(geometry_.size(), queue_, [&](int32_t, int32_t j) {
    if (labels_[j] != 0 || weight_[cost_[j]] < 0.0f) return false;
    labels_[j] = label;
    return true;
  });
  labelled_.insert(labelled_.end(), queue_.begin(), queue_.end());
  return label;
}

namespace {

// Cost arrays of completed fields, kept for the next Complete(): refilling one is cheaper than
// mapping fresh pages for it. Bounded by LazyDistanceField::kPooledBytes.
struct CostArrayPool {
  std::mutex mutex;
  std::vector<std::vector<float>> arrays;
  size_t bytes = 0;

  static CostArrayPool& Get() {
    static CostArrayPool pool;
    return pool;
  }
  // An array of "n" costs, all +infinity.
  std::vector<float> Take(size_t n) {
    std::vector<float> a;
    {
      std::lock_guard lock(mutex);
      if (!arrays.empty()) {
        a = std::move(arrays.back());
        arrays.pop_back();
        bytes -= a.capacity() * sizeof(float);
      }
    }
    a.assign(n, std::numeric_limits<float>::infinity());
    return a;
  }
  void Give(std::vector<float> a) {
    const size_t b = a.capacity() * sizeof(float);
    std::lock_guard lock(mutex);
    if (b == 0 || bytes + b > LazyDistanceField::kPooledBytes) return;
    bytes += b;
    arrays.push_back(std::move(a));
  }
};

}  // namespace

LazyDistanceField::LazyDistanceField() = default;
LazyDistanceField::LazyDistanceField(LazyDistanceField&&) noexcept = default;
LazyDistanceField& LazyDistanceField::operator=(LazyDistanceField&& other) noexcept {
  if (this != &other) {
    if (search_) Search::Give(std::move(search_));
    if (complete_) CostArrayPool::Get().Give(std::move(complete_->cost));
    search_ = std::move(other.search_);
    complete_ = std::move(other.complete_);
    other.complete_.reset();
  }
  return *this;
}
LazyDistanceField::~LazyDistanceField() {
  if (search_) Search::Give(std::move(search_));
  if (complete_) CostArrayPool::Get().Give(std::move(complete_->cost));
}

LazyDistanceField::LazyDistanceField(const Costmap& costmap, Cell source,
                                     const PlanOptions& options)
    : LazyDistanceField(costmap, source, options, nullptr) {}

LazyDistanceField::LazyDistanceField(const Costmap& costmap, Cell source,
                                     const PlanOptions& options,
                                     const TraversableComponents* components) {
  const GridGeometry& geometry = costmap.geometry();
  assert(geometry.cell_count() <= std::numeric_limits<int32_t>::max());
  search_ = Search::Take(geometry.cell_count());
  Search& s = *search_;
  s.geometry = geometry;
  s.Begin(geometry.cell_count());
  s.moves.emplace(costmap, options);
  s.open.Begin(Key(s.moves->min_step()), Key(s.moves->max_step()));
  s.weight = grid_search::StepWeights(options);
  s.cost = costmap.data().data();
  s.filled = false;
  s.drained = false;
  s.source = -1;
  s.settled.clear();
  if (!costmap.IsTraversable(source, options.allow_unknown)) {
    s.drained = true;
    return;
  }
  s.source = geometry.IndexOf(source);
  if (components != nullptr) {
    assert(components->geometry().size() == geometry.size() &&
           components->ComponentOf(source) != 0);
    s.components = components;
    s.source_component = components->ComponentOf(source);
    s.filled = true;
  }
  s.node[s.source].g = 0.0;
  s.node[s.source].stamp = 2 * s.generation;
  s.open.Push({0, 0.0f, static_cast<int32_t>(s.source)});
}

bool LazyDistanceField::Reachable(Cell c) const {
  if (complete_) return complete_->Reachable(c);
  return search_ && search_->geometry.Contains(c) &&
         search_->Reachable(search_->geometry.IndexOf(c));
}

float LazyDistanceField::Cost(Cell c) const {
  constexpr float kUnreachable = std::numeric_limits<float>::infinity();
  if (complete_) return complete_->geometry.Contains(c) ? complete_->At(c) : kUnreachable;
  if (!search_ || !search_->geometry.Contains(c)) return kUnreachable;
  Search& s = *search_;
  const int64_t i = s.geometry.IndexOf(c);
  // Without the flood fill, an unreachable cell drains the search (as ComputeDistanceField).
  if (s.filled && !s.Reachable(i)) return kUnreachable;
  while (!s.Closed(i)) {
    if (!s.SettleNext()) return kUnreachable;
  }
  return static_cast<float>(s.node[i].g);
}

void LazyDistanceField::GrowTo(double bound) const {
  if (search_) search_->GrowTo(Key(bound));
}

void LazyDistanceField::Complete() const {
  if (!search_) return;
  Search& s = *search_;
  s.GrowTo(std::numeric_limits<int64_t>::max());
  DistanceField field;
  field.geometry = s.geometry;
  field.cost = CostArrayPool::Get().Take(static_cast<size_t>(s.geometry.cell_count()));
  for (const int32_t i : s.settled) field.cost[i] = static_cast<float>(s.node[i].g);
  complete_ = std::move(field);
  Search::Give(std::move(search_));
}

std::optional<float> LazyDistanceField::SettledCost(Cell c) const {
  if (complete_) {
    if (!complete_->Reachable(c)) return std::nullopt;
    return complete_->At(c);
  }
  if (!search_ || !search_->geometry.Contains(c)) return std::nullopt;
  const int64_t i = search_->geometry.IndexOf(c);
  if (!search_->Closed(i)) return std::nullopt;
  return static_cast<float>(search_->node[i].g);
}

bool LazyDistanceField::exhausted() const {
  if (!search_) return true;
  Search& s = *search_;
  while (!s.open.Empty() && s.Closed(s.open.Top().index)) s.open.Pop();  // stale entries
  if (s.open.Empty()) s.drained = true;
  return s.drained;
}

}  // namespace vorex
