# ctest `report_browser` (LABEL browser): makes one run directory of each kind with the CLI, writes
# each one's report.html and opens them in headless Chromium (browser_test.cjs). With STUDY=ON it
# runs `urtrace paper --quick` first and opens the study's report too.
#   cmake -DCLI=... -DNODE=... -DWORK=... -DSCRIPT=... -DHOSTILE=hostile.toml [-DSTUDY=ON]
#         -P browser_test.cmake
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
function(run)
  execute_process(COMMAND ${ARGN} WORKING_DIRECTORY ${WORK} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    string(REPLACE ";" " " cmd "${ARGN}")
    message(FATAL_ERROR "`${cmd}` failed (${rc})")
  endif()
endfunction()
set(dirs track-circular tune-linear plan-point-tuned plan-contour plan-whole-arm step-config2)
run(${CLI} --quiet track paper-circular --out track-circular)
run(${CLI} --quiet tune paper-linear --np 8 --generations 3 --out tune-linear)
run(${CLI} --quiet plan paper-apf --tune --np 8 --generations 4 --out plan-point-tuned)
run(${CLI} --quiet plan paper-pdc-apf --out plan-contour)
run(${CLI} --quiet plan ur5-whole-arm --out plan-whole-arm)
run(${CLI} --quiet step --config 2 --duration-s 2 --out step-config2)
# the hostile scenario (hostile.toml), from a directory whose name is a payload too, into run
# directories named by payloads: every user string a page shows
set(hostile_dir "${WORK}/<img src=x onerror=window.__urtracePwned=5>")
file(MAKE_DIRECTORY "${hostile_dir}")
configure_file(${HOSTILE} "${hostile_dir}/hostile.toml" COPYONLY)
set(hostile_track "hostile-track-<svg onload=window.__urtracePwned=6>")
set(hostile_plan "hostile-plan-<b onmouseover=window.__urtracePwned=7>")
run(${CLI} --quiet track "${hostile_dir}/hostile.toml" --out "${hostile_track}")
run(${CLI} --quiet plan "${hostile_dir}/hostile.toml" --out "${hostile_plan}")
list(APPEND dirs "${hostile_track}" "${hostile_plan}")
if(STUDY)
  run(${CLI} --quiet paper --quick --out study)
  list(APPEND dirs study)
endif()
foreach(d ${dirs})
  run(${CLI} report "${d}")
endforeach()
run(${NODE} ${SCRIPT} ${WORK}/screenshots ${dirs})
