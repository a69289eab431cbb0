#include "sceneflow/nn/torch_archive.hpp"

#include <algorithm>
#include <cctype>
#include <string_view>
#include <vector>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/zip_reader.hpp"

namespace sceneflow::nn {

namespace {

bool ends_with(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

bool all_digits(std::string_view s) {
  return !s.empty() &&
         std::all_of(s.begin(), s.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
}

enum class Member { kPickle, kRecord, kStorage, kCode, kDebugInfo };

// What a member of the top folder is, by its name below that folder; false for a name OutputArchive never writes.
bool classify(std::string_view name, Member& kind) {
  if (name == "data.pkl" || name == "constants.pkl") {
    kind = Member::kPickle;
  } else if (name == "version" || name == "byteorder" || name == ".data/version" || name == ".data/serialization_id" ||
             name == ".format_version" || name == ".storage_alignment") {  // records of newer LibTorch writers
    kind = Member::kRecord;
  } else if ((name.rfind("data/", 0) == 0 && all_digits(name.substr(5))) ||
             (name.rfind("constants/", 0) == 0 && all_digits(name.substr(10)))) {
    kind = Member::kStorage;
  } else if (name.rfind("code/", 0) == 0 && ends_with(name, ".py.debug_pkl")) {
    kind = Member::kDebugInfo;
  } else if (name.rfind("code/", 0) == 0 && ends_with(name, ".py")) {
    kind = Member::kCode;
  } else {
    return false;
  }
  return name.find("..") == std::string_view::npos && name.find('\\') == std::string_view::npos;
}

// A line that starts a TorchScript function or method: "def" after the indentation.
bool defines_code(const std::vector<std::uint8_t>& text) {
  bool line_start = true;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = static_cast<char>(text[i]);
    if (c == '\n') {
      line_start = true;
    } else if (line_start && (c == ' ' || c == '\t')) {
      continue;
    } else {
      if (line_start && i + 4 <= text.size() && std::string_view(reinterpret_cast<const char*>(&text[i]), 3) == "def" &&
          std::isspace(text[i + 3])) {
        return true;
      }
      line_start = false;
    }
  }
  return false;
}

}  // namespace

void check_torch_archive(const std::uint8_t* data, std::size_t size, const std::string& path, const std::string& what,
                         const TorchArchiveLimits& limits) {
  const io::ZipReader zip = [&] {
    try {
      return io::ZipReader(data, size, path);
    } catch (const core::FileError& e) {
      throw core::FileError(path, "not a readable " + what + " (" + e.reason() + ")");
    }
  }();
  const std::vector<io::ZipEntry>& entries = zip.entries();
  if (entries.empty()) throw core::FileError(path, "not a " + what + " (an empty zip archive)");
  if (entries.size() > limits.max_entries) {
    throw core::FileError(path, "not a " + what + " (" + std::to_string(entries.size()) + " zip members)");
  }
  const std::string& first = entries.front().name;
  const std::string root = first.substr(0, first.find('/') + 1);
  if (root.size() < 2) throw core::FileError(path, "not a " + what + " (member '" + first + "' outside a folder)");
  bool has_data = false, has_version = false;
  std::uint64_t total = 0;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const io::ZipEntry& e = entries[i];
    Member kind;
    if (e.name.rfind(root, 0) != 0 || !classify(std::string_view(e.name).substr(root.size()), kind)) {
      throw core::FileError(path, "not a " + what + " (unexpected member '" + e.name + "')");
    }
    // LibTorch stores tensor data and pickles as they are and deflates only TorchScript text: a member that
    // inflates (a zip bomb's tool) is bounded by the code limit, every other one by the file's own size.
    const bool text = kind == Member::kCode || kind == Member::kDebugInfo;
    if (e.encrypted || (!text && !e.stored)) {
      throw core::FileError(path, "not a " + what + " (member '" + e.name +
                                      "' is compressed or encrypted, which LibTorch writes only for code)");
    }
    total += e.compressed_size;
    if ((e.stored && e.size != e.compressed_size) || e.compressed_size > size || total > size ||
        (text && e.size > limits.max_code_bytes)) {
      throw core::FileError(path, "corrupt " + what + " (member '" + e.name + "' claims " + std::to_string(e.size) +
                                      " bytes in a " + std::to_string(size) + "-byte file)");
    }
    const std::string_view rel = std::string_view(e.name).substr(root.size());
    has_data = has_data || rel == "data.pkl";
    has_version = has_version || rel == "version";
    if (kind == Member::kPickle && e.size > limits.max_pickle_bytes) {
      throw core::FileError(
          path, "not a " + what + " (member '" + e.name + "' holds " + std::to_string(e.size) + " bytes of pickle)");
    }
    if (kind == Member::kCode && defines_code(zip.read(i, limits.max_code_bytes))) {
      throw core::FileError(path, "not a " + what + " (member '" + e.name +
                                      "' defines TorchScript code, which a sceneflow archive never holds)");
    }
  }
  if (!has_data || !has_version) {
    throw core::FileError(path, "not a " + what + " (no " + root + (has_data ? "version" : "data.pkl") + " member)");
  }
}

}  // namespace sceneflow::nn
