# cairn-tsp-refiner: tsp_refiner.Refine over the mesh; a thin adapter over cairn_refiner.
add_library(cairn_refiner_convert convert.cpp)
target_include_directories(cairn_refiner_convert PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cairn_refiner_convert PUBLIC cairn::refiner cairn::proto)
cairn_warnings(cairn_refiner_convert)
add_executable(cairn-tsp-refiner main.cpp)
target_link_libraries(cairn-tsp-refiner PRIVATE cairn_refiner_convert cairn::mesh spdlog::spdlog CLI11::CLI11)
cairn_warnings(cairn-tsp-refiner)
