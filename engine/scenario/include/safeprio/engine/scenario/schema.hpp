// The scenario file's schema in one place: the keys every mapping accepts and
// the spellings of every enumerated value. The parser (scenario.cpp) accepts
// exactly these keys and spellings and the writer (scenario_yaml.cpp) spells
// values with the same tables; a round-trip test over every key
// (tests/engine/scenario/schema_test.cpp) keeps the writer complete.
#pragma once

#include "safeprio/engine/model/obstacle.hpp"
#include "safeprio/engine/scenario/scenario.hpp"

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace safeprio::engine::schema {

/// One enumerated value and its spelling in the file.
template <class E>
struct Spelling {
  E value;
  const char* text;
};

inline constexpr Spelling<InertiaPolicy> kInertiaPolicies[] = {
    {InertiaPolicy::kStrict, "strict"}, {InertiaPolicy::kRepair, "repair"}, {InertiaPolicy::kWarn, "warn"}};
inline constexpr Spelling<BaseType> kBaseTypes[] = {{BaseType::kFixed, "fixed"}, {BaseType::kFloating, "floating"}};
inline constexpr Spelling<TaskType> kTaskTypes[] = {{TaskType::kCartesianPosition, "cartesian_position"},
                                                    {TaskType::kPosture, "posture"},
                                                    {TaskType::kCartesianOrientation, "cartesian_orientation"},
                                                    {TaskType::kCenterOfMass, "center_of_mass"}};
inline constexpr Spelling<ObstacleType> kObstacleTypes[] = {
    {ObstacleType::kBox, "box"}, {ObstacleType::kSphere, "sphere"}, {ObstacleType::kPlane, "plane"}};
inline constexpr Spelling<Aggregation> kAggregations[] = {{Aggregation::kMax, "max"},
                                                          {Aggregation::kIntegral, "integral"}};
inline constexpr Spelling<FitnessTermType> kFitnessTermTypes[] = {{FitnessTermType::kTracking, "tracking"},
                                                                  {FitnessTermType::kEffort, "effort"}};
inline constexpr Spelling<ErrorNorm> kErrorNorms[] = {
    {ErrorNorm::kL1, "l1"}, {ErrorNorm::kL2, "l2"}, {ErrorNorm::kL2Squared, "l2_squared"}};
inline constexpr Spelling<FitnessAggregation> kFitnessAggregations[] = {
    {FitnessAggregation::kMean, "mean"}, {FitnessAggregation::kQuantile, "quantile"}, {FitnessAggregation::kCvar, "cvar"}};

/// The spelling of `value` ("?" for a value missing from the table).
template <class E>
const char* spell(std::span<const Spelling<E>> table, E value) {
  for (const auto& s : table)
    if (s.value == value) return s.text;
  return "?";
}
template <class E, std::size_t N>
const char* spell(const Spelling<E> (&table)[N], E value) {
  return spell(std::span<const Spelling<E>>(table), value);
}

/// The value spelled `text`, if any.
template <class E, std::size_t N>
std::optional<E> parse(const Spelling<E> (&table)[N], std::string_view text) {
  for (const auto& s : table)
    if (text == s.text) return s.value;
  return std::nullopt;
}

/// "a, b or c", for messages.
template <class E, std::size_t N>
std::string choices(const Spelling<E> (&table)[N]) {
  std::string out;
  for (std::size_t i = 0; i < N; ++i) out += (i == 0 ? "" : i + 1 == N ? " or " : ", ") + std::string(table[i].text);
  return out;
}

/// The keys of one mapping of the file, in the order messages list them.
/// `path` names it as messages do, with "[]" for the items of a list
/// ("tasks[]"); `input_only` names the keys among them that the writer never
/// emits (values in degrees: the writer writes SI units; a tracking term's
/// one-name `task`: the writer writes the list `tasks`).
struct Section {
  std::string path;
  std::vector<std::string> keys;
  std::vector<std::string> input_only;
};

/// Every mapping of the schema whose keys are fixed (mappings of user names,
/// such as robot.packages or optimizer.options, are not listed).
const std::vector<Section>& sections();

/// The keys the mapping at `path` accepts; throws
/// std::out_of_range for a path that is not in sections().
const std::vector<std::string>& keys_of(const std::string& path);

}  // namespace safeprio::engine::schema
