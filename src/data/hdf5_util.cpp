#include "hdf5_util.h"

#include <algorithm>

namespace graspldm_ros::data::hdf5 {

namespace {
constexpr int kGzipLevel = 4;  // as in the original ACRONYM files
}  // namespace

std::vector<hsize_t> shapeOf(const H5::DataSet& ds) {
  const H5::DataSpace space = ds.getSpace();
  std::vector<hsize_t> dims(static_cast<std::size_t>(space.getSimpleExtentNdims()));
  if (!dims.empty()) space.getSimpleExtentDims(dims.data());
  return dims;
}

void writeArray(H5::Group& group, const std::string& name, const std::vector<hsize_t>& dims,
                std::vector<hsize_t> chunk, const H5::PredType& file_type,
                const H5::PredType& memory_type, const void* data, bool track_times) {
  H5::DataSpace space(static_cast<int>(dims.size()), dims.data());
  H5::DSetCreatPropList properties;
  if (!track_times) H5Pset_obj_track_times(properties.getId(), false);
  const bool empty = std::any_of(dims.begin(), dims.end(), [](hsize_t d) { return d == 0; });
  if (!empty) {
    for (std::size_t i = 0; i < dims.size(); ++i) chunk[i] = std::min(chunk[i], dims[i]);
    properties.setChunk(static_cast<int>(chunk.size()), chunk.data());
    properties.setDeflate(kGzipLevel);
  }
  H5::DataSet ds = group.createDataSet(name, file_type, space, properties);
  if (!empty) ds.write(data, memory_type);
}

void writeScalar(H5::Group& group, const std::string& name, double value) {
  H5::DataSet ds = group.createDataSet(name, H5::PredType::IEEE_F64LE, H5::DataSpace(H5S_SCALAR));
  ds.write(&value, H5::PredType::NATIVE_DOUBLE);
}

void writeString(H5::Group& group, const std::string& name, const std::string& value) {
  H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
  type.setCset(H5T_CSET_UTF8);
  type.setStrpad(H5T_STR_NULLTERM);
  H5::DataSet ds = group.createDataSet(name, type, H5::DataSpace(H5S_SCALAR));
  ds.write(value, type);
}

void writeStringAttribute(H5::H5Object& object, const std::string& name, const std::string& value) {
  const H5::StrType type(H5::PredType::C_S1, std::max<std::size_t>(1, value.size()));
  H5::Attribute a = object.createAttribute(name, type, H5::DataSpace(H5S_SCALAR));
  a.write(type, value.empty() ? std::string(" ") : value);
}

void writeDoubleAttribute(H5::H5Object& object, const std::string& name, double value) {
  H5::Attribute a =
      object.createAttribute(name, H5::PredType::IEEE_F64LE, H5::DataSpace(H5S_SCALAR));
  a.write(H5::PredType::NATIVE_DOUBLE, &value);
}

std::string readStringAttribute(const H5::H5Object& object, const std::string& name) {
  if (!object.attrExists(name)) return "";
  const H5::Attribute a = object.openAttribute(name);
  std::string value;
  a.read(a.getStrType(), value);
  if (value == " ") value.clear();
  return value;
}

double readDoubleAttribute(const H5::H5Object& object, const std::string& name, double fallback) {
  if (!object.attrExists(name)) return fallback;
  const H5::Attribute a = object.openAttribute(name);
  double value = fallback;
  a.read(H5::PredType::NATIVE_DOUBLE, &value);
  return value;
}

}  // namespace graspldm_ros::data::hdf5
