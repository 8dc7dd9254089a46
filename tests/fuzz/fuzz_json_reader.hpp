// The body of a libFuzzer target for a reader of JSON documents: the input is
// parsed as JSON text (a parse error, or a number out of range, ends the input
// quietly) and the document handed to `read`, which may reject it only with
// std::invalid_argument. Anything else escaping, or a crash, is a finding.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace safeprio::fuzz {

template <class Read>
int fuzz_json_reader(const std::uint8_t* data, std::size_t size, Read&& read) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {  // a parse error or a number out of range
    return 0;
  }
  try {
    read(json);
  } catch (const std::invalid_argument&) {
  }
  return 0;
}

}  // namespace safeprio::fuzz
