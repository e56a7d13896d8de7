# Repair include paths that the ROS 2 Jazzy PyPI wheels hard-code into their CMake exports.
#
# The wheels are built in a manylinux container whose Python lives in /opt/python/cp311-cp311,
# and every message package's exported target `<pkg>__rosidl_generator_py` lists
#   /opt/python/cp311-cp311/include/python3.11
#   /opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include
# in INTERFACE_INCLUDE_DIRECTORIES.  CMake refuses, at its generate step, any imported target
# whose include directory does not exist, so `rosidl_generate_interfaces` fails on every machine
# but the wheels' build container.
#
# Instead of creating those directories under /opt (root, outside the project) or patching the
# installed wheels, this rewrites the paths on the imported targets, in this CMake run only, to
# the Python and NumPy of the interpreter we build with.  Paths that exist are left untouched, so
# on a regular ROS 2 install (apt, source build) this is a no-op.

function(rhothetaphi_fix_wheel_python_includes)
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
  get_property(imported_targets DIRECTORY PROPERTY IMPORTED_TARGETS)
  set(fixed_count 0)
  foreach(target IN LISTS imported_targets)
    get_target_property(includes ${target} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT includes)
      continue()
    endif()
    set(repaired "")
    set(changed FALSE)
    foreach(dir IN LISTS includes)
      if(NOT EXISTS "${dir}" AND dir MATCHES "^/opt/python/cp[0-9]+-cp[0-9]+/")
        if(dir MATCHES "/numpy/")
          list(APPEND repaired ${Python3_NumPy_INCLUDE_DIRS})
        else()
          list(APPEND repaired ${Python3_INCLUDE_DIRS})
        endif()
        set(changed TRUE)
      else()
        list(APPEND repaired "${dir}")
      endif()
    endforeach()
    if(changed)
      list(REMOVE_DUPLICATES repaired)
      set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${repaired}")
      math(EXPR fixed_count "${fixed_count} + 1")
    endif()
  endforeach()
  if(fixed_count GREATER 0)
    message(STATUS "rhothetaphi: repaired wheel include paths on ${fixed_count} imported targets "
      "(Python: ${Python3_INCLUDE_DIRS}; NumPy: ${Python3_NumPy_INCLUDE_DIRS})")
  endif()
endfunction()
