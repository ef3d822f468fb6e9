# The Python module `urtrace`: the package python/urtrace/ (pure Python: the scenario's tables as
# attributes, the batch evaluator's pickling and SciPy adapter) around the compiled _urtrace,
# assembled in the build tree as build/python/urtrace/ (PYTHONPATH=build/python) and installed
# into Python's site directory under the install prefix.
pybind11_add_module(urtrace_python MODULE module.cpp scenario_toml.cpp)
set_target_properties(urtrace_python PROPERTIES OUTPUT_NAME _urtrace
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/urtrace)
target_link_libraries(urtrace_python PRIVATE urtrace::urtrace urtrace_warnings)

set(URTRACE_PYTHON_FILES urtrace/__init__.py)
foreach(file IN LISTS URTRACE_PYTHON_FILES)
  configure_file(${file} ${CMAKE_BINARY_DIR}/python/${file} COPYONLY)
endforeach()

set(URTRACE_PYTHON_INSTALL_DIR
    "${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
    CACHE STRING "where cmake --install puts the Python package urtrace, under the prefix")
install(TARGETS urtrace_python LIBRARY DESTINATION ${URTRACE_PYTHON_INSTALL_DIR}/urtrace
        COMPONENT python)
install(FILES ${URTRACE_PYTHON_FILES} DESTINATION ${URTRACE_PYTHON_INSTALL_DIR}/urtrace
        COMPONENT python)
