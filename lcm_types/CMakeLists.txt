# Generates C++ headers (target fogslam_lcmtypes) and a Java jar (fogslam_lcmtypes.jar,
# for lcm-spy and lcm-logplayer-gui) from every *.lcm here, into the build tree.
find_program(LCM_GEN lcm-gen REQUIRED)
find_package(Java COMPONENTS Development REQUIRED)
find_file(LCM_JAR lcm.jar PATHS /usr/share/java REQUIRED)

file(GLOB LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
set(gen_cpp ${CMAKE_CURRENT_BINARY_DIR}/include)
set(gen_java ${CMAKE_CURRENT_BINARY_DIR}/java)
set(hpp_files "")
set(java_files "")
foreach(f ${LCM_FILES})
  get_filename_component(stem ${f} NAME_WE)
  list(APPEND hpp_files ${gen_cpp}/fogslam/${stem}.hpp)
  list(APPEND java_files ${gen_java}/fogslam/${stem}.java)
endforeach()

add_custom_command(
  OUTPUT ${hpp_files}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_cpp}
  COMMAND ${LCM_GEN} --cpp --cpp-hpath ${gen_cpp} ${LCM_FILES}
  DEPENDS ${LCM_FILES}
  COMMENT "lcm-gen: C++ headers"
  VERBATIM)
add_custom_target(fogslam_lcmtypes_cpp DEPENDS ${hpp_files})
add_library(fogslam_lcmtypes INTERFACE)
add_dependencies(fogslam_lcmtypes fogslam_lcmtypes_cpp)
target_include_directories(fogslam_lcmtypes INTERFACE ${gen_cpp})
target_link_libraries(fogslam_lcmtypes INTERFACE PkgConfig::LCM)

set(FOGSLAM_LCM_JAR ${CMAKE_BINARY_DIR}/share/java/fogslam_lcmtypes.jar CACHE INTERNAL "")
add_custom_command(
  OUTPUT ${FOGSLAM_LCM_JAR}
  COMMAND ${CMAKE_COMMAND} -E remove_directory ${gen_java}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_java}/classes ${CMAKE_BINARY_DIR}/share/java
  COMMAND ${LCM_GEN} --java --jpath ${gen_java} ${LCM_FILES}
  COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -source 8 -target 8 -cp ${LCM_JAR} -d ${gen_java}/classes ${java_files}
  COMMAND ${Java_JAR_EXECUTABLE} cf ${FOGSLAM_LCM_JAR} -C ${gen_java}/classes .
  DEPENDS ${LCM_FILES}
  COMMENT "lcm-gen: Java jar for lcm-spy"
  VERBATIM)
add_custom_target(fogslam_lcmtypes_jar ALL DEPENDS ${FOGSLAM_LCM_JAR})
