# gearshift_embed_files(<out-var> HEADER <include> NAMESPACE <ns> FUNCTION <fn>
#                       BASE <dir> FILES <files...>)
# Adds a custom command generating a .cpp that defines `fn()` (declared in
# HEADER as `const std::vector<EmbeddedFile>& fn();`) and sets <out-var> to it.
function(gearshift_embed_files out_var)
  cmake_parse_arguments(ARG "" "HEADER;NAMESPACE;FUNCTION;BASE" "FILES" ${ARGN})
  set(output ${CMAKE_CURRENT_BINARY_DIR}/${ARG_FUNCTION}.cpp)
  string(REPLACE ";" "|" file_list "${ARG_FILES}")
  add_custom_command(
    OUTPUT ${output}
    COMMAND ${CMAKE_COMMAND} -DOUTPUT=${output} -DHEADER=${ARG_HEADER}
            -DNAMESPACE=${ARG_NAMESPACE} -DFUNCTION=${ARG_FUNCTION} -DBASE=${ARG_BASE}
            "-DFILES=${file_list}" -P ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
    DEPENDS ${ARG_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
    COMMENT "Embedding ${ARG_FUNCTION}"
    VERBATIM)
  # Generated at build time: kept out of unity batches, so that clang-tidy can
  # lint the batches of a tree that is configured but not built yet.
  set_source_files_properties(${output} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
  set(${out_var} ${output} PARENT_SCOPE)
endfunction()
