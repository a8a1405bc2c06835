# cairn-allocator: allocator.Allocate over the mesh; a thin adapter over cairn_mdvrp.
add_library(cairn_allocator_convert convert.cpp)
target_include_directories(cairn_allocator_convert PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cairn_allocator_convert PUBLIC cairn::mdvrp cairn::proto)
cairn_warnings(cairn_allocator_convert)
add_executable(cairn-allocator main.cpp)
target_link_libraries(cairn-allocator PRIVATE cairn_allocator_convert cairn::mesh spdlog::spdlog CLI11::CLI11)
cairn_warnings(cairn-allocator)
