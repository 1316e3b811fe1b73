// PLY point clouds (ascii, binary little and big endian): the vertex element's x, y, z and,
// when present, intensity (also called scalar_intensity or reflectance). Faces are ignored.
#include <fmt/format.h>

#include <cmath>

#include "hmr/core/error.h"
#include "hmr/frame/reader.h"
#include "hmr/io/ply.h"

namespace hmr {
namespace {

class PlyReader final : public FrameReader {
 public:
  std::string name() const override { return "ply"; }
  std::vector<std::string> extensions() const override { return {".ply"}; }
  int score(const std::filesystem::path&, std::string_view head) const override {
    return head.rfind("ply\n", 0) == 0 || head.rfind("ply\r\n", 0) == 0 ? 10 : 0;
  }
  Frame read(const std::filesystem::path& path, const ReadOptions& options) const override {
    const MappedFile m(path);
    const std::span<const std::uint8_t> bytes(m.data(), m.size());
    const PlyHeader header = parsePlyHeader(bytes, path.string());
    const PlyElement* vertex = header.find("vertex");
    if (vertex == nullptr || vertex->find("x") < 0 || vertex->find("y") < 0 ||
        vertex->find("z") < 0)
      throw InputError(path.string() + ": PLY has no vertex element with x, y, z properties");
    const int ix = vertex->find("x"), iy = vertex->find("y"), iz = vertex->find("z");
    int ii = -1;
    for (const char* n : {"intensity", "scalar_intensity", "reflectance"}) {
      if (ii < 0) ii = vertex->find(n);
    }
    CloudBuilder b(path, static_cast<std::size_t>(vertex->count), options, ii >= 0);
    readPlyData(bytes, path.string(), header,
                {{"vertex", [&](std::uint64_t, const double* s, const std::vector<std::int64_t>&) {
                    b.add(s[ix], s[iy], s[iz], ii >= 0 ? s[ii] : 0.0);
                  }}});
    return b.finish(name());
  }
};

}  // namespace

void registerPlugin_ply(ReaderRegistry& registry) {
  registry.add(std::make_unique<PlyReader>());
}

}  // namespace hmr
