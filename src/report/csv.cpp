#include "graspldm_ros/report/csv.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <stdexcept>

namespace graspldm_ros::report {

namespace {

namespace fs = std::filesystem;

std::string quoteField(const std::string& field) {
  if (field.find_first_of(",\"\r\n") == std::string::npos) return field;
  std::string quoted = "\"";
  for (char c : field) {
    if (c == '"') quoted += '"';  // RFC 4180: a quote inside a quoted field is doubled
    quoted += c;
  }
  quoted += '"';
  return quoted;
}

std::string joinRow(const std::vector<std::string>& fields) {
  std::string line;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i > 0) line += ',';
    line += quoteField(fields[i]);
  }
  line += '\n';
  return line;
}

// Splits a whole file into records; quoted fields may hold commas, quotes and newlines.
// `lines` gets the 1-based line on which each record starts, for error messages.
std::vector<std::vector<std::string>> parseCsv(const std::string& text,
                                               std::vector<std::size_t>* lines) {
  std::vector<std::vector<std::string>> records;
  std::vector<std::string> record;
  std::string field;
  bool in_quotes = false, field_started = false;
  std::size_t line = 1, record_line = 1;
  auto endRecord = [&] {
    // A blank line is not a record (also covers the trailing newline).
    if (!(record.empty() && field.empty() && !field_started)) {
      record.push_back(field);
      records.push_back(std::move(record));
      if (lines) lines->push_back(record_line);
    }
    record.clear();
    field.clear();
    field_started = false;
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_quotes) {
      if (c == '"') {
        if (i + 1 < text.size() && text[i + 1] == '"') {
          field += '"';
          ++i;
        } else {
          in_quotes = false;
        }
      } else {
        if (c == '\n') ++line;
        field += c;
      }
      continue;
    }
    switch (c) {
      case '"':
        in_quotes = true;
        field_started = true;
        break;
      case ',':
        record.push_back(field);
        field.clear();
        field_started = true;  // "a," has two fields even if the second is empty
        break;
      case '\r':
        if (i + 1 < text.size() && text[i + 1] == '\n') break;  // CRLF: the \n ends it
        [[fallthrough]];
      case '\n':
        endRecord();
        ++line;
        record_line = line;
        break;
      default:
        field += c;
        field_started = true;
    }
  }
  if (in_quotes) throw std::runtime_error("unterminated quoted field");
  endRecord();
  return records;
}

std::string readWhole(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open CSV file '" + path + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string describe(const std::vector<std::string>& header) {
  std::string text = joinRow(header);
  text.pop_back();
  return text;
}

}  // namespace

std::string formatNumber(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.9g", value);
  return buffer;
}

CsvWriter::CsvWriter(const std::string& path, std::vector<std::string> header, bool append)
    : path_(path), header_(std::move(header)) {
  if (header_.empty()) throw std::invalid_argument("CSV '" + path + "': empty header");
  const fs::path file(path);
  if (file.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(file.parent_path(), ec);
    if (ec) {
      throw std::runtime_error("cannot create folder for CSV '" + path + "': " + ec.message());
    }
  }
  bool write_header = true;
  bool needs_newline = false;
  std::error_code ec;
  if (append && fs::exists(file, ec) && fs::file_size(file, ec) > 0 && !ec) {
    const std::string text = readWhole(path);
    std::vector<std::vector<std::string>> records;
    try {
      records = parseCsv(text, nullptr);
    } catch (const std::exception& e) {
      throw std::runtime_error("cannot append to CSV '" + path + "': " + e.what());
    }
    if (!records.empty()) {
      if (records.front() != header_) {
        throw std::runtime_error("cannot append to CSV '" + path + "': its header '" +
                                 describe(records.front()) + "' differs from '" +
                                 describe(header_) + "'");
      }
      write_header = false;
      // A job killed mid-row leaves no newline; start the next row on its own line.
      needs_newline = text.back() != '\n';
    }
  }
  out_.open(path, append ? std::ios::app : std::ios::trunc);
  if (!out_) throw std::runtime_error("cannot open CSV '" + path + "' for writing");
  if (needs_newline) out_ << '\n';
  if (write_header) out_ << joinRow(header_);
  out_.flush();
  if (!out_) throw std::runtime_error("cannot write CSV '" + path + "'");
}

void CsvWriter::row(const std::vector<std::string>& fields) {
  if (fields.size() != header_.size()) {
    throw std::invalid_argument("CSV '" + path_ + "': row has " + std::to_string(fields.size()) +
                                " fields, header has " + std::to_string(header_.size()));
  }
  out_ << joinRow(fields);
  out_.flush();  // every row survives a kill
  if (!out_) throw std::runtime_error("cannot write CSV '" + path_ + "'");
}

void CsvWriter::row(const std::vector<double>& values) {
  std::vector<std::string> fields;
  fields.reserve(values.size());
  for (double v : values) fields.push_back(formatNumber(v));
  row(fields);
}

std::size_t CsvTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i] == name) return i;
  }
  throw std::out_of_range("CSV has no column '" + name + "' (columns: " + describe(header) + ")");
}

std::vector<double> CsvTable::numbers(const std::string& name) const {
  const std::size_t index = column(name);
  std::vector<double> values;
  values.reserve(rows.size());
  for (const auto& r : rows) {
    const std::string& s = r[index];
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    // Empty, "nan" and anything that is not entirely a number become NaN.
    const bool ok = !s.empty() && end != s.c_str() && *end == '\0';
    values.push_back(ok ? v : std::nan(""));
  }
  return values;
}

CsvTable readCsv(const std::string& path) {
  const std::string text = readWhole(path);
  std::vector<std::size_t> lines;
  std::vector<std::vector<std::string>> records;
  try {
    records = parseCsv(text, &lines);
  } catch (const std::exception& e) {
    throw std::runtime_error("CSV '" + path + "': " + e.what());
  }
  CsvTable table;
  if (records.empty()) return table;
  table.header = std::move(records.front());
  for (std::size_t i = 1; i < records.size(); ++i) {
    if (records[i].size() != table.header.size()) {
      throw std::runtime_error("CSV '" + path + "' line " + std::to_string(lines[i]) + ": " +
                               std::to_string(records[i].size()) + " fields, header has " +
                               std::to_string(table.header.size()));
    }
    table.rows.push_back(std::move(records[i]));
  }
  return table;
}

}  // namespace graspldm_ros::report
