#include "sceneflow/core/machine.hpp"

#include <fstream>
#include <set>
#include <sstream>

namespace sceneflow::core {

namespace {

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string::npos) return "";
  return s.substr(first, s.find_last_not_of(" \t\r") - first + 1);
}

}  // namespace

CpuInfo parse_cpuinfo(const std::string& text) {
  CpuInfo info;
  info.model = "unknown";
  std::istringstream lines(text);
  std::string line;
  bool have_model = false, have_flags = false;
  while (std::getline(lines, line) && !(have_model && have_flags)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = trim(line.substr(0, colon)), value = trim(line.substr(colon + 1));
    if (key == "model name" && !have_model) {
      info.model = value;
      have_model = true;
    } else if (key == "flags" && !have_flags) {
      std::set<std::string> flags;
      std::istringstream words(value);
      for (std::string w; words >> w;) flags.insert(w);
      for (const char* f : {"sse4_2", "avx", "avx2", "fma", "avx512f", "avx512_vnni"}) {
        if (flags.count(f) != 0) info.features.emplace_back(f);
      }
      have_flags = true;
    }
  }
  return info;
}

CpuInfo cpu_info() {
  std::ifstream in("/proc/cpuinfo");
  if (!in) return parse_cpuinfo("");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_cpuinfo(text.str());
}

}  // namespace sceneflow::core
