add_executable(worldgen main.cpp progress_bar.cpp)
target_link_libraries(worldgen PRIVATE wg_scene wg_io wg_core CLI11::CLI11 wg_warnings wg_optimize)
install(TARGETS worldgen)
