# cmake -DPROGRAM=... -DNAME=... -DCOMMANDS="a;b c;..." -DOUT=... -P MagcalHelpText.cmake
# Writes the --help text of PROGRAM and of each of its (sub)commands into one file, the
# reference installed as the program's documentation (share/doc/<package>/).
set(text "${NAME}: the --help text of every command\n")
foreach(cmd IN ITEMS "" ${COMMANDS})
  separate_arguments(words UNIX_COMMAND "${cmd}")
  execute_process(COMMAND ${PROGRAM} ${words} --help
                  OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${NAME} ${cmd} --help failed (${rc}): ${err}")
  endif()
  string(STRIP "${NAME} ${cmd}" title)
  string(APPEND text "\n==== ${title} --help\n\n${out}")
endforeach()
file(WRITE "${OUT}.tmp" "${text}")
file(RENAME "${OUT}.tmp" "${OUT}")
