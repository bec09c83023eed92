// HDF5 helpers shared by the ACRONYM reader/writer, the dataset files and the planar dataset's
// files (internal to graspldm_data and the planar dataset; not installed).
#pragma once

#include <string>
#include <vector>

#include <H5Cpp.h>

namespace graspldm_ros::data::hdf5 {

/// Silences HDF5's automatic error-stack printing for the lifetime of the guard (we turn errors
/// into exceptions with our own messages) and restores the previous handler afterwards.
class QuietHdf5 {
 public:
  QuietHdf5() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietHdf5(const QuietHdf5&) = delete;
  QuietHdf5& operator=(const QuietHdf5&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

/// Extents of a dataset ({} for a scalar).
std::vector<hsize_t> shapeOf(const H5::DataSet& ds);

/// Creates `dims`-shaped dataset `name` in `group` and writes `data` (row-major). Non-empty
/// arrays are chunked (`chunk`, clipped to `dims`) and gzip-compressed (level 4, as in the
/// ACRONYM files). Without `track_times` identical data gives byte-identical datasets.
void writeArray(H5::Group& group, const std::string& name, const std::vector<hsize_t>& dims,
                std::vector<hsize_t> chunk, const H5::PredType& file_type,
                const H5::PredType& memory_type, const void* data, bool track_times);

/// Scalar float64 dataset `name`.
void writeScalar(H5::Group& group, const std::string& name, double value);

/// Variable-length, NUL-terminated UTF-8 scalar string dataset: what h5py writes for a Python
/// str.
void writeString(H5::Group& group, const std::string& name, const std::string& value);

/// Fixed-length string attribute (an empty string is stored as " ": HDF5 has no empty
/// fixed-length strings; readStringAttribute gives "" back).
void writeStringAttribute(H5::H5Object& object, const std::string& name, const std::string& value);

/// Scalar float64 attribute.
void writeDoubleAttribute(H5::H5Object& object, const std::string& name, double value);

/// The attribute written by writeStringAttribute; "" when there is none.
std::string readStringAttribute(const H5::H5Object& object, const std::string& name);

/// The attribute written by writeDoubleAttribute; `fallback` when there is none.
double readDoubleAttribute(const H5::H5Object& object, const std::string& name, double fallback);

}  // namespace graspldm_ros::data::hdf5
