#pragma once
/// The meta-classes of the 2024 Argoverse 2 scene-flow challenge (bucketed normalized EPE), and where a pair's
/// points get theirs from: the Argoverse 2 category index of the "av2_category" label, or the simulator's
/// semantic class of the "class" label.
///
///   BACKGROUND      no annotated object
///   CAR             REGULAR_VEHICLE
///   OTHER_VEHICLES  BOX_TRUCK, LARGE_VEHICLE, RAILED_VEHICLE, TRUCK, TRUCK_CAB, VEHICULAR_TRAILER,
///                   ARTICULATED_BUS, BUS, SCHOOL_BUS
///   PEDESTRIAN      PEDESTRIAN, STROLLER, WHEELCHAIR, OFFICIAL_SIGNALER
///   WHEELED_VRU     BICYCLE, BICYCLIST, MOTORCYCLE, MOTORCYCLIST, WHEELED_DEVICE, WHEELED_RIDER
/// The other categories (animals and road signs: ANIMAL, DOG, BOLLARD, CONSTRUCTION_BARREL, CONSTRUCTION_CONE,
/// MESSAGE_BOARD_TRAILER, MOBILE_PEDESTRIAN_CROSSING_SIGN, SIGN, STOP_SIGN, TRAFFIC_LIGHT_TRAILER) are not scored,
/// as in the challenge. Simulator classes: car -> CAR, van -> OTHER_VEHICLES, cyclist -> WHEELED_VRU,
/// pedestrian -> PEDESTRIAN, flying object -> not scored, every static class -> BACKGROUND.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"

namespace sceneflow::eval {

enum class MetaClass : std::int8_t { kBackground = 0, kCar, kOtherVehicles, kPedestrian, kWheeledVru };
inline constexpr std::size_t kMetaClassCount = 5;
inline constexpr std::array<MetaClass, kMetaClassCount> kMetaClasses = {
    MetaClass::kBackground, MetaClass::kCar, MetaClass::kOtherVehicles, MetaClass::kPedestrian,
    MetaClass::kWheeledVru};

/// "BACKGROUND", "CAR", "OTHER_VEHICLES", "PEDESTRIAN", "WHEELED_VRU".
std::string to_string(MetaClass c);

/// The 30 Argoverse 2 categories in the order of their indices (alphabetical): "ANIMAL", "ARTICULATED_BUS", ...
const std::vector<std::string>& av2_category_names();

/// The meta-class of an Argoverse 2 category index (-1: background); nullopt for a category that is not scored
/// and for an index outside -1..29.
std::optional<MetaClass> av2_meta_class(std::int32_t category);

/// The meta-class of a simulator semantic class (sim::SemanticClass); nullopt for the flying objects.
std::optional<MetaClass> simulator_meta_class(std::int32_t semantic);

/// Per frame-1 point: its meta-class as an int (MetaClass), or -1 when it is not scored. Empty when the pair has
/// neither an "av2_category" nor a "class" label of its length, so that no per-class metric is possible.
std::vector<std::int8_t> meta_classes(const core::FramePair& pair);

}  // namespace sceneflow::eval
