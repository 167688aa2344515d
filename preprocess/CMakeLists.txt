# Offline construction: input staging, synthetic models, and (later) the forest
# builder. Links only the GL-free part of the engine (core, format).

fv_library(fv_stage
  SOURCES stage/StagedSoup.cpp stage/Stager.cpp stage/MappedArray.cpp stage/BufferedReader.cpp
          stage/PlyReader.cpp stage/ObjReader.cpp stage/StlReader.cpp stage/TextureCache.cpp stage/CreaseNormals.cpp stage/CreaseTable.cpp stage/WeldingSink.cpp stage/GltfReader.cpp stage/PolygonTriangulator.cpp stage/OffReader.cpp stage/AssimpReader.cpp stage/InputFormat.cpp
  PUBLIC_DEPS fv_format fv_image nlohmann_json::nlohmann_json
  PRIVATE_DEPS assimp::assimp)
target_include_directories(fv_stage PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

fv_library(fv_gen
  SOURCES gen/MeshFileWriter.cpp gen/PlyWriter.cpp gen/ObjWriter.cpp gen/StlWriter.cpp gen/GlbWriter.cpp gen/HardCaseInjector.cpp gen/Noise.cpp gen/MarchingCubes.cpp
          gen/Generators.cpp gen/IsosurfaceGenerator.cpp gen/ScanGenerator.cpp gen/AssemblyGenerator.cpp
  PUBLIC_DEPS fv_format
  PRIVATE_DEPS TBB::tbb nlohmann_json::nlohmann_json)
target_include_directories(fv_gen PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

fv_library(fv_build
  SOURCES build/TriangleClipper.cpp build/SahBsp.cpp build/LeafBuilder.cpp build/LeafSimplifier.cpp build/ClusterOrder.cpp build/VoxelGrid.cpp
          build/ChunkScene.cpp build/Sampler.cpp build/ShaderFit.cpp build/InnerNodeBuilder.cpp
          build/Progress.cpp build/Chunker.cpp build/TreeBuilder.cpp build/ForestBuilder.cpp build/ForestOutput.cpp build/ForestRepacker.cpp
  PUBLIC_DEPS fv_stage fv_format embree TBB::tbb
  PRIVATE_DEPS meshoptimizer::meshoptimizer)
target_include_directories(fv_build PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

fv_executable(fv-gen SOURCES tools/fv_gen.cpp DEPS fv_gen CLI11::CLI11)
fv_executable(fv-build SOURCES tools/fv_build.cpp DEPS fv_build CLI11::CLI11)
fv_executable(fv-info SOURCES tools/fv_info.cpp DEPS fv_format fv_io CLI11::CLI11 nlohmann_json::nlohmann_json)
