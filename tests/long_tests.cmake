# Read by ctest (TEST_INCLUDE_FILES in tests/CMakeLists.txt): the discovered GoogleTest cases that
# take longest, with a COST so that a fresh build's ctest starts them first.
foreach(t CliPaper.QuickStudyEndToEndAndResume
          CliTune.CtrlCCheckpointsAndExits130AndResumeEndsAsAnUninterruptedRun
          PaperStudy.TablesEqualTheirPartsAndResumeSkipsFinishedParts
          PaperStudy.AnInterruptedPartCountsEveryAttempt
          CliExport.TheBentContourKeepsTheArmClearAtEverySetPoint
          CliPlan.TheTunedContourFieldKeepsTheWholeArmClearNotOnlyTheTool)
  set_tests_properties(${t} PROPERTIES COST 30)
endforeach()
