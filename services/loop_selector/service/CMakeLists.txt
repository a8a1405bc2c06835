# cairn-loop-selector: loop_selector.SelectLoops over the mesh; a thin adapter over cairn_loop_selector.
add_library(cairn_loop_selector_convert convert.cpp)
target_include_directories(cairn_loop_selector_convert PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cairn_loop_selector_convert PUBLIC cairn::loop_selector cairn::proto)
cairn_warnings(cairn_loop_selector_convert)
add_executable(cairn-loop-selector main.cpp)
target_link_libraries(cairn-loop-selector PRIVATE cairn_loop_selector_convert cairn::mesh spdlog::spdlog CLI11::CLI11)
cairn_warnings(cairn-loop-selector)
