#include "vcore/map/occupancy_map.hpp"

#include <ostream>

namespace vcore::map {

const char* to_string(CellState s) noexcept {
  switch (s) {
    case CellState::kFree: return "free";
    case CellState::kOccupied: return "occupied";
    case CellState::kUnknown: return "unknown";
  }
  return "?";
}

std::ostream& operator<<(std::ostream& os, CellState s) { return os << to_string(s); }

}  // namespace vcore::map
