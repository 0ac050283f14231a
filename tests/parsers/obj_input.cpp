// The OBJ loader (scene/obj_loader.cpp through scene::load_scene) on one
// input: an OBJ file, then optionally a separator line `%%` and an MTL file
// beside it, scene.mtl (`mtllib scene.mtl` in the OBJ reads it).
#include "parsers/parser_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace penumbra;
  static const parsers::InputFolder folder;
  const std::string path = folder.write(data, size, {"scene.obj", "scene.mtl"}).string();
  return parsers::expect_value_or_input_error([&] { return scene::load_scene(path); },
                                              parsers::check_scene);
}
