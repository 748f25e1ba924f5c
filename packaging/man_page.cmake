# SPDX-License-Identifier: Apache-2.0
# One gzipped man page from a program's own --help and --version, by help2man (cmake -P):
#   cmake -DHELP2MAN=... -DPROGRAM=/path/to/prog -DNAME="one line" -DSECTION=1 -DOUTPUT=prog.1.gz
#         [-DINCLUDE=extra.h2m] [-DSUBCOMMANDS=ON] -P man_page.cmake
# SUBCOMMANDS: a COMMANDS section with each subcommand's --help, the subcommands read from the
# "Subcommands:" list of the program's --help (CLI11's layout), so a new one needs no edit here.
# The program runs by its bare name, so its help says "Usage: prog", not the build path.
get_filename_component(dir "${PROGRAM}" DIRECTORY)
get_filename_component(prog "${PROGRAM}" NAME)
get_filename_component(out_dir "${OUTPUT}" DIRECTORY)
string(REGEX REPLACE "\\.gz$" "" page "${OUTPUT}")
set(run ${CMAKE_COMMAND} -E env "PATH=${dir}:$ENV{PATH}")

# roff-safe literal text: backslashes doubled, a leading . or ' made inert.
function(roff_literal text out)
  string(REPLACE "\\" "\\e" text "${text}")
  string(REGEX REPLACE "(^|\n)([.'])" "\\1\\\\&\\2" text "${text}")
  set(${out} "${text}" PARENT_SCOPE)
endfunction()

set(includes)
if(INCLUDE)
  list(APPEND includes --include "${INCLUDE}")
endif()
if(SUBCOMMANDS)
  execute_process(COMMAND ${run} ${prog} --help OUTPUT_VARIABLE help RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${prog} --help: exit ${rc}")
  endif()
  string(REGEX REPLACE ".*\nSubcommands:\n" "" list "${help}")
  string(REPLACE "\n" ";" list "${list}")
  set(text "[COMMANDS]\n")
  foreach(line IN LISTS list)
    if(NOT line MATCHES "^  ([a-z0-9][a-z0-9-]*)")
      continue()
    endif()
    set(sub ${CMAKE_MATCH_1})
    execute_process(COMMAND ${run} ${prog} ${sub} --help OUTPUT_VARIABLE sub_help
                    RESULT_VARIABLE rc)
    if(NOT rc EQUAL 0)
      message(FATAL_ERROR "${prog} ${sub} --help: exit ${rc}")
    endif()
    string(STRIP "${sub_help}" sub_help)
    roff_literal("${sub_help}" sub_help)
    string(APPEND text ".SS \"${prog} ${sub}\"\n.nf\n${sub_help}\n.fi\n")
  endforeach()
  file(WRITE "${page}.commands.h2m" "${text}")
  list(APPEND includes --include "${page}.commands.h2m")
endif()

file(MAKE_DIRECTORY "${out_dir}")
execute_process(COMMAND ${run} ${HELP2MAN} --no-info --no-discard-stderr --section=${SECTION}
                        "--name=${NAME}" ${includes} --output=${page} ${prog}
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "help2man ${prog}: exit ${rc}")
endif()
# -n: no name or time stamp in the gzip header (a reproducible package); -9: lintian asks for it.
execute_process(COMMAND gzip -9nf "${page}" RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "gzip ${page}: exit ${rc}")
endif()
