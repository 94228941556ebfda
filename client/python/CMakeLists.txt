# The armbench Python package, assembled in this build directory (build/client/python): the
# sources of client/python/armbench, the stubs protoc generates (proto/, as armbench/v1/), the
# version and the figures' palette (sim/palette.h, as palette.json). PYTHONPATH=this
# directory imports it; `pip install --no-deps` installs it (pyproject.toml); `cmake --install`
# puts armbench/ in lib/python3/dist-packages, where Debian's python3 finds it.
set(ARMBENCH_PY_SOURCES
  armbench/__init__.py
  armbench/client.py
  armbench/files.py
  armbench/plot.py
  armbench/requests.py
  armbench/stream_check.py
  armbench/study.py
  armbench/v1/__init__.py
  pyproject.toml
)
set(ARMBENCH_PY_DIR ${CMAKE_CURRENT_BINARY_DIR})
set(ARMBENCH_PY_OUTPUTS)
foreach(source IN LISTS ARMBENCH_PY_SOURCES)
  add_custom_command(
    OUTPUT ${ARMBENCH_PY_DIR}/${source}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/${source}
            ${ARMBENCH_PY_DIR}/${source}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${source}
    VERBATIM)
  list(APPEND ARMBENCH_PY_OUTPUTS ${ARMBENCH_PY_DIR}/${source})
endforeach()
foreach(stub armbench_pb2.py armbench_pb2_grpc.py)
  add_custom_command(
    OUTPUT ${ARMBENCH_PY_DIR}/armbench/v1/${stub}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${PROJECT_BINARY_DIR}/proto/python/armbench/v1/${stub}
            ${ARMBENCH_PY_DIR}/armbench/v1/${stub}
    DEPENDS ${PROJECT_BINARY_DIR}/proto/python/armbench/v1/${stub} armbench_proto_python
    VERBATIM)
  list(APPEND ARMBENCH_PY_OUTPUTS ${ARMBENCH_PY_DIR}/armbench/v1/${stub})
endforeach()
file(CONFIGURE OUTPUT ${ARMBENCH_PY_DIR}/armbench/_version.py
     CONTENT "__version__ = \"${PROJECT_VERSION}\"  # project(VERSION) of CMakeLists.txt\n")
add_custom_command(
  OUTPUT ${ARMBENCH_PY_DIR}/armbench/palette.json
  COMMAND armbench_palette_json ${ARMBENCH_PY_DIR}/armbench/palette.json
  DEPENDS armbench_palette_json
  VERBATIM)
list(APPEND ARMBENCH_PY_OUTPUTS ${ARMBENCH_PY_DIR}/armbench/palette.json)
add_custom_target(armbench_python ALL DEPENDS ${ARMBENCH_PY_OUTPUTS})

# Debian's python3 reads /usr/lib/python3/dist-packages (the deb puts the package there).
install(DIRECTORY ${ARMBENCH_PY_DIR}/armbench DESTINATION lib/python3/dist-packages
        PATTERN __pycache__ EXCLUDE)
