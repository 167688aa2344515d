# Tests mirror the modules; benchmarks and fuzz targets are separate executables.
find_package(GTest REQUIRED)
include(GoogleTest)

# Test support: the independent ground truth (Embree) and small helpers.
fv_library(fv_test_support
  SOURCES support/RayCastReference.cpp support/ForestRasterizer.cpp support/TestUtil.cpp support/PlyFixture.cpp
          support/HttpTestServer.cpp
  PUBLIC_DEPS fv_stage fv_format fv_image embree TBB::tbb)
target_compile_definitions(fv_test_support PUBLIC FV_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
# The bench's peers and plots: one indexed mesh (meshoptimizer), drawn with GL.
fv_library(fv_bench_support
  SOURCES support/MeshModel.cpp support/GlMeshRenderer.cpp support/Plot.cpp
  PUBLIC_DEPS fv_stage fv_render fv_image
  PRIVATE_DEPS meshoptimizer::meshoptimizer PkgConfig::STB)

if(FV_FUZZ)
  foreach(target PlyReaderFuzz ObjReaderFuzz StlReaderFuzz GltfReaderFuzz OffReaderFuzz AssimpReaderFuzz)
    add_executable(${target} fuzz/${target}.cpp)
    fv_target_defaults(${target})
    target_link_libraries(${target} PRIVATE fv_stage)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
  add_executable(LeafCodingFuzz fuzz/LeafCodingFuzz.cpp)
  fv_target_defaults(LeafCodingFuzz)
  target_link_libraries(LeafCodingFuzz PRIVATE fv_format)
  target_link_options(LeafCodingFuzz PRIVATE -fsanitize=fuzzer)
  return()
endif()

# fv_test(NAME SOURCES... DEPS ...): one GoogleTest executable per module.
function(fv_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  fv_target_defaults(${name})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} fv_test_support GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

fv_test(core_tests SOURCES engine/core/AtomicFileTest.cpp engine/core/ErrorTest.cpp engine/core/CommandLineTest.cpp
        DEPS fv_core CLI11::CLI11)
fv_test(image_tests SOURCES engine/image/ImageMetricsTest.cpp engine/image/ImageFilesTest.cpp DEPS fv_image OpenEXR::OpenEXR)
fv_test(format_tests
  SOURCES engine/format/ChecksumTest.cpp engine/format/OctahedralTest.cpp engine/format/PayloadCodecTest.cpp
          engine/format/PayloadCompressionTest.cpp engine/format/LeafMeshCodingTest.cpp
          engine/format/LeafClustersTest.cpp engine/format/VoxelClustersTest.cpp engine/format/ForestManifestTest.cpp
  DEPS fv_format)
fv_test(stage_tests
  SOURCES preprocess/stage/PlyReaderTest.cpp preprocess/stage/StagerTest.cpp preprocess/stage/StagedSoupTest.cpp
          preprocess/stage/MappedArrayTest.cpp preprocess/stage/InputFormatTest.cpp
          preprocess/stage/ObjReaderTest.cpp preprocess/stage/StlReaderTest.cpp preprocess/stage/GltfReaderTest.cpp preprocess/stage/OffReaderTest.cpp preprocess/stage/CreaseTableTest.cpp
  DEPS fv_stage)
fv_test(gen_tests SOURCES preprocess/gen/MarchingCubesTest.cpp preprocess/gen/GeneratorsTest.cpp DEPS fv_gen)
fv_test(runtime_tests
  SOURCES engine/cache/LruCacheTest.cpp engine/io/FetchQueueTest.cpp engine/io/HttpDataSourceTest.cpp engine/scene/SceneTest.cpp
          engine/refine/RefinerTest.cpp engine/refine/ToleranceGovernorTest.cpp
  DEPS fv_refine fv_cache fv_build)
add_dependencies(runtime_tests fv-gen fv-info)
fv_test(build_tests
  SOURCES preprocess/build/ShaderFitTest.cpp preprocess/build/TriangleClipperTest.cpp preprocess/build/SahBspTest.cpp
          preprocess/build/ClusterOrderTest.cpp preprocess/build/LeafSimplifierTest.cpp
  DEPS fv_build)
fv_test(integration_tests
  SOURCES integration/StageCliTest.cpp integration/RealModelsTest.cpp integration/ForestBuildTest.cpp
  DEPS fv_build)
add_dependencies(integration_tests fv-gen fv-build fv-info farvoxels bench_render fv-bench fv-reference)
fv_test(render_tests SOURCES integration/RenderTest.cpp integration/HardCasesTest.cpp integration/GroundTruthTest.cpp
        integration/GpuArenaTest.cpp engine/render/DepthPyramidTest.cpp
        support/RenderCompare.cpp DEPS fv_app fv_build)
add_dependencies(render_tests fv-gen farvoxels fv-bench)

fv_executable(fv-reference SOURCES bench/fv_reference.cpp DEPS fv_test_support CLI11::CLI11)
fv_executable(fv-raster SOURCES bench/fv_raster.cpp DEPS fv_test_support CLI11::CLI11)
fv_executable(bench_sampling SOURCES bench/bench_sampling.cpp DEPS fv_build CLI11::CLI11)
fv_executable(fv-bench SOURCES bench/fv_bench.cpp DEPS fv_app fv_bench_support fv_test_support CLI11::CLI11)
fv_executable(bench_render SOURCES bench/bench_render.cpp DEPS fv_app fv_test_support CLI11::CLI11 nlohmann_json::nlohmann_json)
fv_executable(bench_build SOURCES bench/bench_build.cpp DEPS fv_build fv_gen fv_test_support CLI11::CLI11 nlohmann_json::nlohmann_json)
