#include "sceneflow/io/av2_categories.hpp"

#include <algorithm>

namespace sceneflow::io {

const std::vector<std::string>& av2_category_names() {
  static const std::vector<std::string> kNames = {
      "ANIMAL",         "ARTICULATED_BUS",
      "BICYCLE",        "BICYCLIST",
      "BOLLARD",        "BOX_TRUCK",
      "BUS",            "CONSTRUCTION_BARREL",
      "CONSTRUCTION_CONE", "DOG",
      "LARGE_VEHICLE",  "MESSAGE_BOARD_TRAILER",
      "MOBILE_PEDESTRIAN_CROSSING_SIGN", "MOTORCYCLE",
      "MOTORCYCLIST",   "OFFICIAL_SIGNALER",
      "PEDESTRIAN",     "RAILED_VEHICLE",
      "REGULAR_VEHICLE", "SCHOOL_BUS",
      "SIGN",           "STOP_SIGN",
      "STROLLER",       "TRAFFIC_LIGHT_TRAILER",
      "TRUCK",          "TRUCK_CAB",
      "VEHICULAR_TRAILER", "WHEELCHAIR",
      "WHEELED_DEVICE", "WHEELED_RIDER"};
  return kNames;
}

std::int32_t av2_category_index(const std::string& name) {
  const auto& names = av2_category_names();
  const auto it = std::lower_bound(names.begin(), names.end(), name);  // the list is sorted
  return it != names.end() && *it == name ? static_cast<std::int32_t>(it - names.begin()) : -1;
}

}  // namespace sceneflow::io
