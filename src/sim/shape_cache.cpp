#include "graspldm_ros/sim/shape_cache.h"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <system_error>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include "graspldm_ros/core/hashing.h"
#include "graspldm_ros/core/user_cache.h"

namespace fs = std::filesystem;

namespace graspldm_ros::sim {
namespace {

// Layout (native endianness, like every cache of this package: same-machine files):
//   "GLDMHULL"  u32 version  char[16] key  u64 hulls  { u64 n, 3n doubles (column-major) }*
//   u64 FNV-1a of every byte before it.
// Version 1 (before the shared cache) had no key and no checksum.
constexpr char kMagic[8] = {'G', 'L', 'D', 'M', 'H', 'U', 'L', 'L'};
constexpr std::uint32_t kVersion = 2;
constexpr std::size_t kKeyChars = 16;
constexpr std::uint64_t kMaxHulls = 100000, kMaxHullVertices = 1000000;
constexpr const char* kEntrySuffix = ".hulls";
constexpr const char* kTempMarker = ".hulls.tmp.";
constexpr const char* kLockSuffix = ".lock";

/// Reads fixed-size values from a byte buffer; every read checks the bounds.
struct Reader {
  const std::string& bytes;
  std::size_t pos = 0;
  bool get(void* out, std::size_t n) {
    if (n > bytes.size() - pos) return false;
    std::memcpy(out, bytes.data() + pos, n);
    pos += n;
    return true;
  }
  template <typename T>
  bool get(T& v) {
    return get(&v, sizeof v);
  }
};

template <typename T>
void put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

std::string defaultShapeCacheDir() { return core::userCacheDir("shapes"); }

std::string resolveShapeCacheDir(const std::string& value) {
  return core::resolveCacheDir(value, "shapes");
}

std::string shapeCacheFile(const std::string& dir, const std::string& key) {
  return (fs::path(dir) / (key + kEntrySuffix)).string();
}

bool readShapeCacheEntry(const std::string& path, const std::string& key,
                         std::vector<Eigen::Matrix3Xd>& hulls) {
  std::ifstream in(path, std::ios::binary);
  if (!in || key.size() != kKeyChars) return false;
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.size() < sizeof(std::uint64_t)) return false;
  // The checksum first: nothing below is trusted from a damaged file.
  const std::size_t body = bytes.size() - sizeof(std::uint64_t);
  std::uint64_t stored = 0;
  std::memcpy(&stored, bytes.data() + body, sizeof stored);
  core::Fnv1a64 h;
  h.add(bytes.data(), body);
  if (h.value != stored) return false;

  Reader r{bytes};
  char magic[8], stored_key[kKeyChars];
  std::uint32_t version = 0;
  std::uint64_t count = 0;
  if (!r.get(magic, 8) || std::memcmp(magic, kMagic, 8) != 0 || !r.get(version) ||
      version != kVersion || !r.get(stored_key, kKeyChars) ||
      std::memcmp(stored_key, key.data(), kKeyChars) != 0 || !r.get(count) || count == 0 ||
      count > kMaxHulls) {
    return false;
  }
  std::vector<Eigen::Matrix3Xd> out;
  out.reserve(count);
  for (std::uint64_t k = 0; k < count; ++k) {
    std::uint64_t n = 0;
    if (!r.get(n) || n < 4 || n > kMaxHullVertices) return false;
    Eigen::Matrix3Xd hull(3, static_cast<Eigen::Index>(n));
    if (!r.get(hull.data(), 3 * n * sizeof(double)) || !hull.allFinite()) return false;
    out.push_back(std::move(hull));
  }
  if (r.pos != body) return false;  // trailing bytes: not a file this code wrote
  hulls = std::move(out);
  return true;
}

bool writeShapeCacheEntry(const std::string& path, const std::string& key,
                          const std::vector<Eigen::Matrix3Xd>& hulls) {
  if (key.size() != kKeyChars || hulls.empty()) return false;
  std::string bytes(kMagic, 8);
  put(bytes, kVersion);
  bytes.append(key);
  put(bytes, static_cast<std::uint64_t>(hulls.size()));
  for (const auto& hull : hulls) {
    put(bytes, static_cast<std::uint64_t>(hull.cols()));
    bytes.append(reinterpret_cast<const char*>(hull.data()),
                 static_cast<std::size_t>(hull.size()) * sizeof(double));
  }
  core::Fnv1a64 h;
  h.add(bytes.data(), bytes.size());
  put(bytes, h.value);

  std::error_code ec;
  fs::create_directories(fs::path(path).parent_path(), ec);
  // A name no other writer uses (process id, then a counter for this process's threads), so two
  // writers of one key never write into the same file; the rename publishes a whole entry.
  static std::atomic<unsigned> counter{0};
  const std::string tmp = path.substr(0, path.size() - std::strlen(kEntrySuffix)) + kTempMarker +
                          std::to_string(::getpid()) + "." + std::to_string(counter++);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return false;
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      fs::remove(tmp, ec);
      return false;
    }
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    return false;
  }
  return true;
}

ShapeCacheLock::ShapeCacheLock(const std::string& dir, const std::string& key) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  const std::string path = (fs::path(dir) / (key + kLockSuffix)).string();
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) return;
  int rc;
  do {
    rc = ::flock(fd_, LOCK_EX);
  } while (rc != 0 && errno == EINTR);
  if (rc != 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

ShapeCacheLock::~ShapeCacheLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flock
}

std::string ShapeCacheReport::describe() const {
  std::ostringstream s;
  s << (dir.empty() ? "(no cache folder: set GRASPLDM_CACHE_DIR or HOME)" : dir) << ": ";
  s << entries << (entries == 1 ? " entry" : " entries") << " (" << hulls << " hulls), " << invalid
    << " invalid, " << other << " other files, ";
  s.setf(std::ios::fixed);
  s.precision(2);
  s << static_cast<double>(bytes) / (1024.0 * 1024.0) << " MiB";
  return s.str();
}

ShapeCacheReport shapeCacheReport(const std::string& dir) {
  ShapeCacheReport report;
  report.dir = dir;
  std::error_code ec;
  if (dir.empty() || !fs::is_directory(dir, ec)) return report;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file(ec)) continue;
    const std::string name = e.path().filename().string();
    const bool temp = name.find(kTempMarker) != std::string::npos;
    const bool entry = !temp && endsWith(name, kEntrySuffix);
    if (!entry && !temp && !endsWith(name, kLockSuffix)) continue;  // not the cache's
    report.bytes += e.file_size(ec);
    if (!entry) {
      ++report.other;
      continue;
    }
    std::vector<Eigen::Matrix3Xd> hulls;
    if (readShapeCacheEntry(e.path().string(), e.path().stem().string(), hulls)) {
      ++report.entries;
      report.hulls += hulls.size();
    } else {
      ++report.invalid;
    }
  }
  return report;
}

std::size_t clearShapeCache(const std::string& dir) {
  std::size_t removed = 0;
  std::error_code ec;
  if (dir.empty() || !fs::is_directory(dir, ec)) return 0;
  std::vector<fs::path> doomed;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.find(kTempMarker) != std::string::npos || endsWith(name, kEntrySuffix) ||
        endsWith(name, kLockSuffix)) {
      doomed.push_back(e.path());
    }
  }
  for (const fs::path& p : doomed) removed += fs::remove(p, ec) ? 1 : 0;
  return removed;
}

}  // namespace graspldm_ros::sim
