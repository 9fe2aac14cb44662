# The Python module `worldgen` (nanobind): thin bindings, one file per layer, forwarding to
# the libraries; stubs (.pyi) generated from the compiled module.
find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
# found again each time: an isolated `pip install .` brings nanobind from a folder that is gone
# by the next configure
unset(nanobind_DIR CACHE)
find_package(nanobind CONFIG REQUIRED)

nanobind_add_module(_worldgen NB_STATIC
  src/module.cpp src/errors.cpp src/noise.cpp src/model.cpp src/scene.cpp src/render.cpp src/sim.cpp)
target_link_libraries(_worldgen PRIVATE wg_scene wg_sim wg_render wg_volume wg_model wg_noise wg_core wg_optimize)
# (not wg_warnings: nanobind's headers shadow their own members under -Wshadow)

set(_stubs ${CMAKE_CURRENT_BINARY_DIR}/stubs)
nanobind_add_stub(_worldgen_stub
  MODULE _worldgen
  RECURSIVE
  OUTPUT_PATH ${_stubs}
  OUTPUT ${_stubs}/_worldgen/__init__.pyi ${_stubs}/_worldgen/noise.pyi ${_stubs}/_worldgen/model.pyi ${_stubs}/_worldgen/thermo.pyi
  PYTHON_PATH $<TARGET_FILE_DIR:_worldgen>
  DEPENDS _worldgen)

install(TARGETS _worldgen LIBRARY DESTINATION worldgen COMPONENT python)
install(DIRECTORY ${_stubs}/_worldgen DESTINATION worldgen COMPONENT python)
