// image.exr: the linear values behind a rendering, as OpenEXR float channels
// (Imf::OutputFile), so that they read back bit for bit.
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStdIO.h>

#include <stdexcept>

#include "output/image.h"
#include "util/atomic_file.h"

namespace penumbra::output {
namespace {

// The three channels of an interleaved R, G, B float image of `width`
// pixels a row.
Imf::FrameBuffer rgb_slices(float* base, int width) {
  const std::size_t pixel = 3 * sizeof(float), row = pixel * std::size_t(width);
  char* bytes = reinterpret_cast<char*>(base);
  Imf::FrameBuffer fb;
  fb.insert("R", Imf::Slice(Imf::FLOAT, bytes, pixel, row));
  fb.insert("G", Imf::Slice(Imf::FLOAT, bytes + sizeof(float), pixel, row));
  fb.insert("B", Imf::Slice(Imf::FLOAT, bytes + 2 * sizeof(float), pixel, row));
  return fb;
}

}  // namespace

void write_exr(const std::filesystem::path& path, const Image& img) {
  if (img.width <= 0 || img.height <= 0 ||
      img.linear.size() != 3 * std::size_t(img.width) * std::size_t(img.height))
    throw std::runtime_error(path.string() + ": no linear image to write");
  Imf::Header header(img.width, img.height);
  header.compression() = Imf::ZIP_COMPRESSION;  // lossless
  for (const char* c : {"R", "G", "B"}) header.channels().insert(c, Imf::Channel(Imf::FLOAT));
  Imf::StdOSStream stream;
  try {
    // OpenEXR only reads through the frame buffer's pointers.
    std::vector<float> pixels = img.linear;
    Imf::OutputFile file(stream, header);
    file.setFrameBuffer(rgb_slices(pixels.data(), img.width));
    file.writePixels(img.height);
  } catch (const std::exception& e) {
    throw std::runtime_error(path.string() + ": OpenEXR encoding failed: " + e.what());
  }
  write_bytes_atomically(path, stream.str());
}

Image read_exr(const std::filesystem::path& path) {
  try {
    Imf::InputFile file(path.string().c_str());
    const Imath::Box2i window = file.header().dataWindow();
    Image img;
    img.width = window.max.x - window.min.x + 1;
    img.height = window.max.y - window.min.y + 1;
    for (const char* c : {"R", "G", "B"})
      if (!file.header().channels().findChannel(c))
        throw std::runtime_error(std::string("no channel ") + c);
    img.linear.assign(3 * std::size_t(img.width) * std::size_t(img.height), 0.0f);
    // The slices' origin is pixel (0, 0) of the data window.
    float* origin =
        img.linear.data() - 3 * (std::ptrdiff_t(window.min.y) * img.width + window.min.x);
    file.setFrameBuffer(rgb_slices(origin, img.width));
    file.readPixels(window.min.y, window.max.y);
    return img;
  } catch (const std::exception& e) {
    throw std::runtime_error(path.string() + ": cannot read EXR: " + e.what());
  }
}

}  // namespace penumbra::output
