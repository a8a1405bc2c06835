include(GoogleTest)

# Shared test helpers (random samples, isolated meshes, process helpers).
add_library(cairn_test_support STATIC support/random_sample.cpp support/mesh_env.cpp support/process.cpp)
target_include_directories(cairn_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(cairn_test_support PUBLIC CAIRN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(cairn_test_support PUBLIC cairn::proto cairn::mesh GTest::gtest)
cairn_warnings(cairn_test_support)

# cairn_test(<name> SOURCES ... DEPS ... [LABELS ...]): one gtest binary, its tests discovered.
function(cairn_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} cairn_test_support GTest::gtest_main)
  cairn_warnings(${name})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  gtest_discover_tests(${name}
    PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT}
               ENVIRONMENT "CAIRN_BIN_DIR=${CMAKE_BINARY_DIR}/bin;CAIRN_DATA_DIR=${CMAKE_SOURCE_DIR}/data"
    DISCOVERY_TIMEOUT 30)
endfunction()

add_subdirectory(proto)
add_subdirectory(mesh)
add_subdirectory(orchestration)
add_subdirectory(service)
add_subdirectory(sim)
add_subdirectory(geometry)
add_subdirectory(pose_graph)
add_subdirectory(registration)
add_subdirectory(cloud_io)
add_subdirectory(place_recognition)
add_subdirectory(tsp)
add_subdirectory(loop_selector)
add_subdirectory(mdvrp)
add_subdirectory(refiner)
add_subdirectory(topo)
add_subdirectory(frontier)
add_subdirectory(mapper)
add_subdirectory(store)
add_subdirectory(explore)
