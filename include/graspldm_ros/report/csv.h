// Small CSV writer/reader for logs and report tables.
//
// The writer flushes every row, so a training log or a dataset statistic survives a kill, and
// can append to an existing file (resume) after checking that its header matches. Fields that
// contain a comma, quote or newline are quoted (RFC 4180). ROS-free.
#pragma once

#include <fstream>
#include <map>
#include <string>
#include <vector>

namespace graspldm_ros::report {

class CsvWriter {
 public:
  /// Opens `path` (creating parent folders). append = false truncates and writes the header;
  /// append = true keeps the existing rows when the file's header equals `header` (else throws
  /// std::runtime_error saying so) and writes the header only if the file is new or empty.
  CsvWriter(const std::string& path, std::vector<std::string> header, bool append = false);

  /// One row; throws std::invalid_argument unless it has as many fields as the header.
  void row(const std::vector<std::string>& fields);
  /// Numbers are written with up to 9 significant digits (NaN as "nan").
  void row(const std::vector<double>& values);

  const std::vector<std::string>& header() const { return header_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::vector<std::string> header_;
  std::ofstream out_;
};

/// Formats a number as the writer does.
std::string formatNumber(double value);

/// A parsed CSV file: header and rows as strings.
struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  /// Index of a column; throws std::out_of_range naming it when absent.
  std::size_t column(const std::string& name) const;
  /// A column converted to doubles ("nan", "" → NaN).
  std::vector<double> numbers(const std::string& name) const;
};

/// Reads a CSV file written by CsvWriter (or any RFC 4180 file). Throws std::runtime_error when
/// the file is missing or a row has the wrong number of fields.
CsvTable readCsv(const std::string& path);

}  // namespace graspldm_ros::report
