# Writes OUTPUT, a C++ fragment with the bytes of every file under DIR, for a fuzzer that rebuilds a fixture
# folder from memory (no path to find at run time):
#   static const unsigned char kEmbedded0[] = {...};  ...
#   static const EmbeddedFile kEmbeddedFiles[] = {{"relative/path", kEmbedded0, size}, ...};
# The including file defines struct EmbeddedFile { const char* path; const unsigned char* bytes; std::size_t size; }.
#   cmake -DDIR=<folder> -DOUTPUT=<file> -P embed_files.cmake
if(NOT DIR OR NOT OUTPUT)
  message(FATAL_ERROR "usage: cmake -DDIR=<folder> -DOUTPUT=<file> -P embed_files.cmake")
endif()
file(GLOB_RECURSE files RELATIVE "${DIR}" "${DIR}/*")
list(SORT files)
set(arrays "")
set(table "")
set(index 0)
foreach(file IN LISTS files)
  file(READ "${DIR}/${file}" hex HEX)
  string(LENGTH "${hex}" digits)
  math(EXPR size "${digits} / 2")
  if(size EQUAL 0)
    set(bytes "0")
  else()
    string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," bytes "${hex}")
  endif()
  string(APPEND arrays "static const unsigned char kEmbedded${index}[] = {${bytes}};\n")
  string(APPEND table "    {\"${file}\", kEmbedded${index}, ${size}},\n")
  math(EXPR index "${index} + 1")
endforeach()
file(WRITE "${OUTPUT}.tmp" "// Generated from ${DIR} by fuzz/embed_files.cmake; do not edit.\n${arrays}"
     "static const EmbeddedFile kEmbeddedFiles[] = {\n${table}};\n")
file(RENAME "${OUTPUT}.tmp" "${OUTPUT}")
