// Small helpers for the dataset tests: edit text files in place and capture DatasetError.
#pragma once

#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mdevio/datasets/dataset_error.h"

namespace mdevio::test {

inline std::vector<std::string> ReadLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  std::string l;
  while (std::getline(in, l)) lines.push_back(l);
  return lines;
}

inline void WriteLines(const std::string& path, const std::vector<std::string>& lines) {
  std::ofstream out(path);
  for (const auto& l : lines) out << l << '\n';
}

// Replaces 1-based line `line` of a file.
inline void ReplaceLine(const std::string& path, int line, const std::string& text) {
  auto lines = ReadLines(path);
  ASSERT_LE(line, static_cast<int>(lines.size())) << path;
  lines[line - 1] = text;
  WriteLines(path, lines);
}

// Removes every line that starts with `prefix`.
inline void RemoveLinesStartingWith(const std::string& path, const std::string& prefix) {
  auto lines = ReadLines(path);
  std::vector<std::string> kept;
  for (const auto& l : lines)
    if (l.rfind(prefix, 0) != 0) kept.push_back(l);
  ASSERT_LT(kept.size(), lines.size()) << "no line starts with '" << prefix << "' in " << path;
  WriteLines(path, kept);
}

// Runs f; returns the DatasetError it threw (a test failure if it threw nothing or another type).
inline datasets::DatasetError CaptureError(const std::function<void()>& f) {
  try {
    f();
  } catch (const datasets::DatasetError& e) {
    return e;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected DatasetError, got another exception: " << e.what();
    return datasets::DatasetError("", 0, "", "wrong exception type");
  }
  ADD_FAILURE() << "expected DatasetError, nothing was thrown";
  return datasets::DatasetError("", 0, "", "nothing thrown");
}

// Number of non-blank lines that do not start with '#'.
inline int CountDataLines(const std::string& path) {
  int n = 0;
  for (const auto& l : ReadLines(path))
    if (!l.empty() && l[0] != '#' && l.find_first_not_of(" \r\t") != std::string::npos) ++n;
  return n;
}

}  // namespace mdevio::test
