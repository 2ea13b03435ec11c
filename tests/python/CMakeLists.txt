# The Python module's pytest suites, one CTest test per file (label `python`; `shared` and
# `shared-data` too for those that read ARMKIT_SHARED_DIR). Without pybind11 the tests report
# "skipped: <why>"; run_pytest.py does the same when numpy or pytest is missing.
set(py_tests model ik planning task bench)
set(py_shared_tests dask)
if(ARMKIT_PYTHON_MISSING)
  foreach(t IN LISTS py_tests py_shared_tests)
    add_test(NAME python.${t} COMMAND ${CMAKE_COMMAND} -E echo "skipped: ${ARMKIT_PYTHON_MISSING}")
    set_tests_properties(python.${t} PROPERTIES LABELS python SKIP_REGULAR_EXPRESSION "skipped:")
  endforeach()
  return()
endif()
foreach(t IN LISTS py_tests py_shared_tests)
  add_test(NAME python.${t}
           COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_pytest.py
                   ${CMAKE_CURRENT_SOURCE_DIR}/test_${t}.py
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set(labels python)
  if(t IN_LIST py_shared_tests)
    list(APPEND labels shared shared-data)
  endif()
  set_tests_properties(python.${t} PROPERTIES LABELS "${labels}" SKIP_REGULAR_EXPRESSION "skipped:"
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;ARMKIT_SHARED_DIR=${ARMKIT_SHARED_DIR}"
    TIMEOUT 600)
endforeach()
