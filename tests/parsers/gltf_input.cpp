// The glTF loader (scene/gltf_loader.cpp through scene::load_scene) on one
// input: a binary .glb if it starts with glTF's magic "glTF", else a .gltf
// text, then optionally a separator line `%%` and an external buffer beside
// it, scene.bin (`"uri": "scene.bin"`).
#include "parsers/parser_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace penumbra;
  static const parsers::InputFolder folder;
  const bool binary = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
  const std::string path =
      folder.write(data, size, {binary ? "scene.glb" : "scene.gltf", "scene.bin"}).string();
  return parsers::expect_value_or_input_error([&] { return scene::load_scene(path); },
                                              parsers::check_scene);
}
