// The JSON scene loader (scene/json_loader.cpp through scene::load_scene) on
// one input: a JSON scene, then optionally, each after a separator line
// `%%`, the OBJ it may include (`"obj": "scene.obj"`) and that OBJ's MTL
// (scene.mtl).
#include "parsers/parser_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace penumbra;
  static const parsers::InputFolder folder;
  const std::string path =
      folder.write(data, size, {"scene.json", "scene.obj", "scene.mtl"}).string();
  return parsers::expect_value_or_input_error([&] { return scene::load_scene(path); },
                                              parsers::check_scene);
}
