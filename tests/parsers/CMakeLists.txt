# The parsers' entry points (docs/testing.md, "Parser targets"), one file
# each, built two ways from the same sources:
#  - PENUMBRA_PARSER_TARGETS (clang, preset `parsers`): parse_<input>, a
#    libFuzzer program (-fsanitize=fuzzer; the libraries are instrumented
#    by the options of the root CMakeLists.txt);
#  - PENUMBRA_BUILD_TESTS: replay_<input>, the entry point with replay.cpp's
#    main, which CTest runs on the seed inputs as parsers.<input>.
# The scene inputs need the scene module only; the points file and
# solution.json are read by the output module; `mesh` (the meshers on what
# the OBJ loader parses) needs the mesh module.
set(parser_inputs obj json gltf points solution mesh)
set(parser_library_obj penumbra_scene)
set(parser_library_json penumbra_scene)
set(parser_library_gltf penumbra_scene)
set(parser_library_points penumbra_output)
set(parser_library_solution penumbra_output)
set(parser_library_mesh penumbra_mesh TBB::tbb)
# Seed inputs, by folder and the ending of the files taken from it: the
# target's own folder of tests/data/parsers/ (whole inputs, several files
# joined by `%%` lines, and every input a long run found a defect with),
# then the shipped scenes and the bad cases of tests/data/scenes/ that are
# one file.
set(data ${PROJECT_SOURCE_DIR}/tests/data)
set(parser_seeds_obj ${data}/parsers/obj --ext=.obj ${data}/scenes ${PROJECT_SOURCE_DIR}/scenes)
set(parser_seeds_json ${data}/parsers/json --ext=.json ${data}/scenes ${PROJECT_SOURCE_DIR}/scenes)
set(parser_seeds_gltf ${data}/parsers/gltf --ext=.gltf ${data}/scenes --ext=.glb ${data}/scenes)
set(parser_seeds_points ${data}/parsers/points)
set(parser_seeds_solution ${data}/parsers/solution)
set(parser_seeds_mesh ${data}/parsers/obj --ext=.obj ${data}/scenes ${PROJECT_SOURCE_DIR}/scenes)

foreach(input ${parser_inputs})
  set(lib ${parser_library_${input}})
  if(PENUMBRA_PARSER_TARGETS)
    add_executable(parse_${input} ${input}_input.cpp)
    target_link_libraries(parse_${input} PRIVATE ${lib})
    target_include_directories(parse_${input} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
    target_link_options(parse_${input} PRIVATE -fsanitize=fuzzer)
    # The seeds for tests/parsers/short_runs.sh, one argument a line.
    string(REPLACE ";" "\n" seed_lines "${parser_seeds_${input}}")
    file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/parse_${input}.seeds "${seed_lines}\n")
  endif()
  if(PENUMBRA_BUILD_TESTS)
    add_executable(replay_${input} ${input}_input.cpp replay.cpp)
    target_link_libraries(replay_${input} PRIVATE ${lib} penumbra_warnings)
    target_include_directories(replay_${input} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
    add_test(NAME parsers.${input} COMMAND replay_${input} ${parser_seeds_${input}})
    set_tests_properties(parsers.${input} PROPERTIES TIMEOUT 120)
  endif()
endforeach()
