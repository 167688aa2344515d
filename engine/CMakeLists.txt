# The runtime library, one static target per part. core and format are free of GL and
# are all that preprocess/ links.
fv_library(fv_core
  SOURCES core/Error.cpp core/MemoryPolicy.cpp core/ProcessStats.cpp core/AtomicFile.cpp core/TempFile.cpp core/ReadFile.cpp
  PUBLIC_DEPS Threads::Threads)
target_include_directories(fv_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

fv_library(fv_format
  SOURCES format/Checksum.cpp format/PayloadCodec.cpp format/PayloadCompression.cpp format/TreeIndex.cpp
          format/ForestManifest.cpp format/ForestFiles.cpp format/LeafClusters.cpp format/VoxelClusters.cpp
          format/LeafMeshCoding.cpp
  PUBLIC_DEPS fv_core glm::glm
  PRIVATE_DEPS nlohmann_json::nlohmann_json PkgConfig::ZSTD meshoptimizer::meshoptimizer)

# Image files (PNG through stb, OpenEXR): frame export, references, tests.
fv_library(fv_image
  SOURCES image/Image.cpp image/ImageMetrics.cpp
  PUBLIC_DEPS fv_core glm::glm
  PRIVATE_DEPS OpenEXR::OpenEXR PkgConfig::STB)

# Data access: DataSource (local files, HTTP), the runtime Forest, the fetch queue.
fv_library(fv_io
  SOURCES io/DataSource.cpp io/LocalDataSource.cpp io/HttpDataSource.cpp io/Forest.cpp io/FetchQueue.cpp
  PUBLIC_DEPS fv_format Threads::Threads
  PRIVATE_DEPS CURL::libcurl)

# Caches: the byte-budgeted LRU (header) and the RAM node store.
fv_library(fv_cache SOURCES cache/NodeStore.cpp PUBLIC_DEPS fv_io)

# The scene: ECS, scene files, camera paths.
fv_library(fv_scene
  SOURCES scene/Entity.cpp scene/Scene.cpp scene/CameraPath.cpp scene/JsonInput.cpp
  PUBLIC_DEPS fv_io
  PRIVATE_DEPS nlohmann_json::nlohmann_json)

# View-dependent refinement (no GL: everything GL sits behind RefineBackend).
fv_library(fv_refine SOURCES refine/Refiner.cpp refine/ToleranceGovernor.cpp PUBLIC_DEPS fv_scene)

# GL 4.5 rendering; shaders are embedded from assets/shaders at build time.
file(GLOB FV_SHADER_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/assets/shaders/*)
set(FV_SHADERS_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/FvShaders.cpp)
add_custom_command(
  OUTPUT ${FV_SHADERS_CPP}
  COMMAND ${CMAKE_COMMAND} -DDIR=${CMAKE_SOURCE_DIR}/assets/shaders -DOUT=${FV_SHADERS_CPP}
          -P ${CMAKE_SOURCE_DIR}/cmake/EmbedShaders.cmake
  DEPENDS ${FV_SHADER_FILES} ${CMAKE_SOURCE_DIR}/cmake/EmbedShaders.cmake
  COMMENT "Embedding shaders")
fv_library(fv_render
  SOURCES render/GlProgram.cpp render/RenderTarget.cpp render/GpuArena.cpp render/ForestRenderer.cpp
          render/SplatRasterizer.cpp render/DepthPyramid.cpp
          ${FV_SHADERS_CPP}
  PUBLIC_DEPS fv_refine fv_cache fv_image PkgConfig::EPOXY
  PRIVATE_DEPS TBB::tbb)
