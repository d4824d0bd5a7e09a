#include "grasp/core/types.h"

namespace grasp::core {

std::string_view FingerName(Finger finger) {
  switch (finger) {
    case Finger::kThumb:
      return "thumb";
    case Finger::kIndex:
      return "index";
    case Finger::kMiddle:
      return "middle";
  }
  return "unknown";
}

}  // namespace grasp::core
