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

}  // namespace graspldm_ros::data::hdf5
