// .npz archives through libzip.
#include <fmt/format.h>
#include <zip.h>

#include <memory>

#include "hmr/core/atomic_file.h"
#include "hmr/core/error.h"
#include "hmr/io/npy.h"

namespace hmr {
namespace {

struct ZipCloser {
  void operator()(zip_t* z) const { zip_discard(z); }
};
struct ZipFileCloser {
  void operator()(zip_file_t* f) const { zip_fclose(f); }
};

constexpr time_t kFixedMtime = 1577836800;  // 2020-01-01T00:00:00Z

std::string zipErrorText(int code) {
  zip_error_t error;
  zip_error_init_with_code(&error, code);
  std::string text = zip_error_strerror(&error);
  zip_error_fini(&error);
  return text;
}

}  // namespace

NpzArchive readNpz(const std::filesystem::path& path, std::uint64_t max_entry_bytes) {
  return readNpz(path, NpzKeyFilter(), max_entry_bytes);
}

NpzArchive readNpz(const std::filesystem::path& path, const NpzKeyFilter& wanted,
                   std::uint64_t max_entry_bytes) {
  const std::string file = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(fmt::format("{}: no such file", file));
  }
  int code = 0;
  std::unique_ptr<zip_t, ZipCloser> zip(zip_open(file.c_str(), ZIP_RDONLY, &code));
  if (!zip) {
    throw InputError(
        fmt::format("{}: not a readable .npz (zip) archive: {}", file, zipErrorText(code)));
  }
  NpzArchive archive;
  const zip_int64_t entries = zip_get_num_entries(zip.get(), 0);
  for (zip_int64_t i = 0; i < entries; ++i) {
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat_index(zip.get(), static_cast<zip_uint64_t>(i), 0, &st) != 0) {
      throw InputError(
          fmt::format("{}: cannot read zip entry {}: {}", file, i, zip_strerror(zip.get())));
    }
    std::string name = st.name != nullptr ? st.name : "";
    if (name.size() < 5 || name.substr(name.size() - 4) != ".npy") continue;
    const std::string key = name.substr(0, name.size() - 4);
    if (wanted && !wanted(key)) continue;
    const std::string what = fmt::format("{}, key '{}'", file, key);
    if ((st.valid & ZIP_STAT_SIZE) == 0) throw InputError(what + ": entry has no size");
    if (st.size > max_entry_bytes) {
      throw InputError(fmt::format("{}: entry of {} bytes exceeds the limit of {} bytes", what,
                                   st.size, max_entry_bytes));
    }
    // Deflate expands at most ~1032:1; a larger claim is a corrupt entry (or a zip bomb), so
    // nothing is allocated for it.
    if ((st.valid & ZIP_STAT_COMP_SIZE) != 0) {
      const bool stored = (st.valid & ZIP_STAT_COMP_METHOD) != 0 && st.comp_method == ZIP_CM_STORE;
      const std::uint64_t most = stored ? st.comp_size : st.comp_size * 1032 + 65536;
      if (st.size > most) {
        throw InputError(
            fmt::format("{}: entry claims {} bytes from {} compressed bytes (corrupt archive)",
                        what, st.size, st.comp_size));
      }
    }
    std::unique_ptr<zip_file_t, ZipFileCloser> entry(
        zip_fopen_index(zip.get(), static_cast<zip_uint64_t>(i), 0));
    if (!entry) {
      throw InputError(fmt::format("{}: cannot open entry: {}", what, zip_strerror(zip.get())));
    }
    std::string bytes(static_cast<std::size_t>(st.size), '\0');
    std::size_t got = 0;
    while (got < bytes.size()) {
      const zip_int64_t n = zip_fread(entry.get(), bytes.data() + got, bytes.size() - got);
      if (n < 0) {
        throw InputError(fmt::format("{}: corrupt entry after {} bytes: {}", what, got,
                                     zip_file_strerror(entry.get())));
      }
      if (n == 0) break;
      got += static_cast<std::size_t>(n);
    }
    if (got != bytes.size()) {
      throw InputError(
          fmt::format("{}: entry truncated at {} of {} bytes", what, got, bytes.size()));
    }
    archive[key] = parseNpy(bytes, what);
  }
  return archive;
}

const NpyArray& requireKey(const NpzArchive& archive, const std::string& key,
                           const std::string& file, std::string_view contents) {
  const auto it = archive.find(key);
  if (it == archive.end()) {
    throw InputError(fmt::format("{}: missing key '{}'{}", file, key,
                                 contents.empty() ? "" : fmt::format(" ({})", contents)));
  }
  return it->second;
}

void writeNpz(const std::filesystem::path& path, const NpzArchive& archive, bool compress) {
  writeFileAtomically(path, [&](const std::filesystem::path& temp) {
    int code = 0;
    std::unique_ptr<zip_t, ZipCloser> zip(zip_open(temp.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &code));
    if (!zip)
      throw IoError(fmt::format("{}: cannot create: {}", temp.string(), zipErrorText(code)));
    std::vector<std::string> buffers;  // libzip reads them at zip_close
    buffers.reserve(archive.size());
    for (const auto& [key, array] : archive) {
      buffers.push_back(serializeNpy(array));
      zip_source_t* source =
          zip_source_buffer(zip.get(), buffers.back().data(), buffers.back().size(), 0);
      if (source == nullptr)
        throw IoError(fmt::format("{}: {}", temp.string(), zip_strerror(zip.get())));
      const zip_int64_t index = zip_file_add(zip.get(), (key + ".npy").c_str(), source,
                                             ZIP_FL_OVERWRITE | ZIP_FL_ENC_UTF_8);
      if (index < 0) {
        zip_source_free(source);
        throw IoError(
            fmt::format("{}: cannot add '{}': {}", temp.string(), key, zip_strerror(zip.get())));
      }
      zip_set_file_compression(zip.get(), static_cast<zip_uint64_t>(index),
                               compress ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 0);
      // A fixed timestamp, so that the same arrays always give the same bytes.
      zip_file_set_mtime(zip.get(), static_cast<zip_uint64_t>(index), kFixedMtime, 0);
    }
    if (zip_close(zip.get()) != 0) {
      throw IoError(fmt::format("{}: cannot write: {}", temp.string(), zip_strerror(zip.get())));
    }
    (void)zip.release();  // zip_close freed it
  });
}

}  // namespace hmr
