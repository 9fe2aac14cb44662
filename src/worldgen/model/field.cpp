#include <worldgen/model/field.h>

namespace wg::model {

namespace {
constexpr std::string_view kNames[kElementTypeCount] = {"air", "soil", "rock", "water", "cloud", "snow", "vegetation"};
}

bool parse_element_type(std::string_view name, ElementType& out) {
  for (int i = 0; i < kElementTypeCount; ++i)
    if (kNames[i] == name) {
      out = ElementType(i);
      return true;
    }
  return false;
}

std::string_view element_type_name(ElementType t) {
  const auto i = int(t);
  return i >= 0 && i < kElementTypeCount ? kNames[i] : std::string_view("unknown");
}

}  // namespace wg::model
