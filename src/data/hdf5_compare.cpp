#include "graspldm_ros/data/hdf5_compare.h"

#include <hdf5.h>

#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "graspldm_ros/data/grasp_dataset.h"
#include "hdf5_util.h"

namespace graspldm_ros::data {
namespace {

/// Closes an HDF5 identifier of any kind when it goes out of scope.
class Handle {
 public:
  explicit Handle(hid_t id = H5I_INVALID_HID) : id_(id) {}
  ~Handle() {
    if (id_ >= 0) H5Idec_ref(id_);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_;
};

/// Path → object type of every object below the root.
std::map<std::string, H5O_type_t> listObjects(hid_t file) {
  std::map<std::string, H5O_type_t> objects;
  const auto visit = [](hid_t, const char* name, const H5O_info_t* info, void* data) -> herr_t {
    auto* out = static_cast<std::map<std::string, H5O_type_t>*>(data);
    (*out)[std::string("/") + (std::strcmp(name, ".") == 0 ? "" : name)] = info->type;
    return 0;
  };
  H5Ovisit2(file, H5_INDEX_NAME, H5_ITER_INC, visit, &objects, H5O_INFO_BASIC);
  return objects;
}

std::vector<hsize_t> extents(hid_t space) {
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(rank > 0 ? rank : 0);
  if (rank > 0) H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  return dims;
}

/// The values of a dataset or attribute, comparable byte for byte: variable-length strings are
/// read as texts (their in-memory pointers differ), everything else in its native memory type.
struct Values {
  std::vector<unsigned char> bytes;
  std::vector<std::string> strings;
  std::size_t element_size = 1;
  bool operator==(const Values& o) const { return bytes == o.bytes && strings == o.strings; }
  std::size_t firstDifference(const Values& o) const {
    if (!strings.empty() || !o.strings.empty()) {
      for (std::size_t i = 0; i < std::min(strings.size(), o.strings.size()); ++i) {
        if (strings[i] != o.strings[i]) return i;
      }
      return std::min(strings.size(), o.strings.size());
    }
    for (std::size_t i = 0; i < std::min(bytes.size(), o.bytes.size()); ++i) {
      if (bytes[i] != o.bytes[i]) return i / element_size;
    }
    return std::min(bytes.size(), o.bytes.size()) / element_size;
  }
};

template <typename Read>
bool readValues(hid_t file_type, hid_t space, Read read, Values& out) {
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  if (n < 0) return false;
  if (H5Tis_variable_str(file_type) > 0) {
    Handle mem(H5Tcopy(H5T_C_S1));
    H5Tset_size(mem.get(), H5T_VARIABLE);
    H5Tset_cset(mem.get(), H5Tget_cset(file_type));  // no UTF-8 → ASCII conversion
    std::vector<char*> texts(static_cast<std::size_t>(n), nullptr);
    if (read(mem.get(), texts.data()) < 0) return false;
    for (char* t : texts) out.strings.emplace_back(t ? t : "");
    H5Dvlen_reclaim(mem.get(), space, H5P_DEFAULT, texts.data());
    return true;
  }
  Handle mem(H5Tget_native_type(file_type, H5T_DIR_ASCEND));
  out.element_size = H5Tget_size(mem.get());
  out.bytes.assign(static_cast<std::size_t>(n) * out.element_size, 0);
  return read(mem.get(), out.bytes.data()) >= 0;
}

class Comparer {
 public:
  Comparer(std::size_t max_differences) : max_(max_differences) {}
  std::vector<std::string> differences;

  bool full() const { return differences.size() >= max_; }
  void add(const std::string& line) {
    if (!full()) differences.push_back(line);
  }

  void compareTypedValues(const std::string& what, hid_t type_a, hid_t space_a, hid_t type_b,
                          hid_t space_b, const Values& va, const Values& vb) {
    if (H5Tequal(type_a, type_b) <= 0) return add(what + ": types differ");
    if (extents(space_a) != extents(space_b)) return add(what + ": shapes differ");
    if (!(va == vb)) {
      add(what + ": values differ (first at element " + std::to_string(va.firstDifference(vb)) +
          ")");
    }
  }

  void compareAttributes(const std::string& path, hid_t a, hid_t b) {
    const std::vector<std::string> names_a = attributeNames(a), names_b = attributeNames(b);
    if (names_a != names_b) return add(path + ": attribute names differ");
    for (const std::string& name : names_a) {
      Handle aa(H5Aopen(a, name.c_str(), H5P_DEFAULT)), ab(H5Aopen(b, name.c_str(), H5P_DEFAULT));
      Handle ta(H5Aget_type(aa.get())), tb(H5Aget_type(ab.get()));
      Handle sa(H5Aget_space(aa.get())), sb(H5Aget_space(ab.get()));
      Values va, vb;
      const bool ok_a = readValues(
          ta.get(), sa.get(), [&](hid_t m, void* buf) { return H5Aread(aa.get(), m, buf); }, va);
      const bool ok_b = readValues(
          tb.get(), sb.get(), [&](hid_t m, void* buf) { return H5Aread(ab.get(), m, buf); }, vb);
      if (!ok_a || !ok_b) {
        add(path + "@" + name + ": unreadable");
        continue;
      }
      compareTypedValues(path + "@" + name, ta.get(), sa.get(), tb.get(), sb.get(), va, vb);
    }
  }

  void compareDatasets(const std::string& path, hid_t file_a, hid_t file_b) {
    Handle da(H5Dopen2(file_a, path.c_str(), H5P_DEFAULT));
    Handle db(H5Dopen2(file_b, path.c_str(), H5P_DEFAULT));
    if (!da.valid() || !db.valid()) return add(path + ": unreadable");
    Handle ta(H5Dget_type(da.get())), tb(H5Dget_type(db.get()));
    Handle sa(H5Dget_space(da.get())), sb(H5Dget_space(db.get()));
    if (H5Tequal(ta.get(), tb.get()) <= 0) return add(path + ": types differ");
    if (extents(sa.get()) != extents(sb.get())) return add(path + ": shapes differ");
    Values va, vb;
    const auto reader = [](hid_t d, hid_t s) {
      return
          [d, s](hid_t m, void* buf) { return H5Dread(d, m, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf); };
    };
    if (!readValues(ta.get(), sa.get(), reader(da.get(), sa.get()), va) ||
        !readValues(tb.get(), sb.get(), reader(db.get(), sb.get()), vb)) {
      return add(path + ": unreadable");
    }
    compareTypedValues(path, ta.get(), sa.get(), tb.get(), sb.get(), va, vb);
    compareAttributes(path, da.get(), db.get());
  }

 private:
  static std::vector<std::string> attributeNames(hid_t object) {
    std::vector<std::string> names;
    const auto visit = [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
      static_cast<std::vector<std::string>*>(data)->emplace_back(name);
      return 0;
    };
    hsize_t index = 0;
    H5Aiterate2(object, H5_INDEX_NAME, H5_ITER_INC, &index, visit, &names);
    return names;
  }
  std::size_t max_;
};

}  // namespace

std::vector<std::string> compareHdf5Files(const std::string& a, const std::string& b,
                                          std::size_t max_differences) {
  std::lock_guard<std::mutex> lock(hdf5Mutex());
  hdf5::QuietHdf5 quiet;
  Comparer cmp(max_differences);
  Handle fa(H5Fopen(a.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  Handle fb(H5Fopen(b.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!fa.valid()) cmp.add(a + ": cannot open as HDF5");
  if (!fb.valid()) cmp.add(b + ": cannot open as HDF5");
  if (!fa.valid() || !fb.valid()) return cmp.differences;

  const auto objects_a = listObjects(fa.get()), objects_b = listObjects(fb.get());
  for (const auto& [path, type] : objects_a) {
    if (cmp.full()) break;
    const auto it = objects_b.find(path);
    if (it == objects_b.end()) {
      cmp.add(path + ": only in " + a);
      continue;
    }
    if (it->second != type) {
      cmp.add(path + ": a group in one file, a dataset in the other");
      continue;
    }
    if (type == H5O_TYPE_DATASET) {
      cmp.compareDatasets(path, fa.get(), fb.get());
    } else if (type == H5O_TYPE_GROUP) {
      Handle ga(H5Gopen2(fa.get(), path.c_str(), H5P_DEFAULT));
      Handle gb(H5Gopen2(fb.get(), path.c_str(), H5P_DEFAULT));
      if (ga.valid() && gb.valid()) cmp.compareAttributes(path, ga.get(), gb.get());
    }
  }
  for (const auto& [path, type] : objects_b) {
    if (cmp.full()) break;
    if (!objects_a.count(path)) cmp.add(path + ": only in " + b);
  }
  return cmp.differences;
}

}  // namespace graspldm_ros::data
