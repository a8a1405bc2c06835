add_executable(cairn-diag main.cpp)
target_link_libraries(cairn-diag PRIVATE cairn::mesh spdlog::spdlog CLI11::CLI11)
cairn_warnings(cairn-diag)
