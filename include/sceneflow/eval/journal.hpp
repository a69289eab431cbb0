#pragma once
/// The scores of an `eval` run written pair by pair, so that a run of hours (NSFP, test-time optimisation)
/// survives an interruption: started again with the same journal and arguments it scores only the pairs the
/// journal lacks and reports exactly what the uninterrupted run would (wall times aside).
///
/// The file is JSON lines: a header naming the run (its pair files, its methods, the options that change a
/// score), then one record per pair with every method's exact sums and seconds, appended and flushed to disk
/// as soon as the pair is scored. A record cut short by a kill is dropped on reopening.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sceneflow/eval/evaluate.hpp"

namespace sceneflow::eval {

/// One pair's scores: one entry per method, in the run's method order.
struct JournalRecord {
  std::string file;
  std::vector<SceneResult> scenes;
  std::vector<double> seconds;
};

/// Exact (lossless) JSON of a scene's sums, and back; scene_from_json throws core::Error on a malformed record.
nlohmann::json scene_to_json(const SceneResult& scene);
SceneResult scene_from_json(const nlohmann::json& j);

class EvalJournal {
 public:
  /// Opens `path`, creating it with `header` when it does not exist. An existing journal must have been written
  /// by a run with the same header (else core::FileError naming `path` says so); its complete records are
  /// read and a torn last line is cut off.
  EvalJournal(std::string path, nlohmann::json header);

  /// The records already in the journal, in the order they were scored.
  const std::vector<JournalRecord>& records() const { return records_; }

  /// Appends one record and flushes it to disk (core::FileError naming the file when that fails).
  void append(JournalRecord record);

 private:
  std::string path_;
  std::vector<JournalRecord> records_;
};

}  // namespace sceneflow::eval
