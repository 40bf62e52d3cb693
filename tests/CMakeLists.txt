# One GoogleTest executable per module: tests/<module>/*_test.cpp, labelled with the module's name.
# Tests find shipped data (sample_frames/, examples/) through BIAX_SOURCE_DIR. A module's tests
# may draw on other libraries (BIAX_TEST_LIBS_<module>): the camera's and the tracker's are checked
# on frames and checkerboards of the synthetic camera, whose truth is in the tracker's terms.
include(GoogleTest)
# The tests that run the biax binary, and the slow ones (gtest patterns), by module: labels
# runs_biax and slow (below).
set(BIAX_RUNS_BIAX_common AtomicFileTest.TheCommandsWriteToStdoutAndRefuseToDestroyADevice ReadFile.EveryCommandRefusesAFolderForAFile)
set(BIAX_RUNS_BIAX_camera RealCameraRun.*)
set(BIAX_SLOW_camera Checkerboard.CornersAreFoundWhereTheyWereDrawn)
set(BIAX_RUNS_BIAX_tracking DetectCli.* TrackFlags.* TrackLoads.* GreyFrames.* Messages.* OutputFolders.* TrackGeometry.*
    TrackEndToEnd.Cli*)
set(BIAX_SLOW_tracking SupersampledCamera.EverySubPixelPhaseIsDetectedAtBothSizes SupersampledCamera.HexagonsUnderABlurOf1_5PxAreAllFound
    SupersampledCamera.SmallStickersBesideANeighboursFaceAreRefinedOnLinearFrames SupersampledCamera.TheRadiusIsIndependentOfBlurContrastAndJpeg
    SupersampledCamera.StickersLighterThanBlackAreRefined SupersampledCamera.StickersOfReflectance0_30AreFoundOnlyAtTheBrightThreshold
    SupersampledCamera.GreyStickersAreAllFoundAtTheBrightThresholdWhichAutoChooses SupersampledCamera.DarkStickersKeepOtsusThreshold
    ChromaRotation.* CorruptFrames.AreReportedAndRotationCsvHoldsNoNan)
set(BIAX_RUNS_BIAX_synthetic Evaluate.CliReportsAndRejectsBadInput Render.StateFileThroughTheCli)
set(BIAX_SLOW_dem RegionStress.* WallMirror.TheTwoSideWallsMoveEquallyAndHoldTheirMean
    WallSurface.AnAffinelyMovingPackingFeelsNoFrictionFromWallsThatFollowIt Packing.DenseHexagonPackingCompressedFastStaysStableAndReachesEquilibrium
    NarrowPhaseSearch.PolygonPairsGiveTheExhaustiveManifold Packing.DiskPackingReachesEquilibriumUnderServoWalls ApiExample.*
    PolygonContacts.CachedSeparatingAxisGivesTheFullTestsManifoldExactly)
set(BIAX_RUNS_BIAX_biaxial CrashConsistency.* SimulateFolder.* PeriodicRun.StaticPackingHoldsTheServoTargetInItsOwnStress
    PeriodicRun.ShearHoldsSigma3AndMobilisesStrength PeriodicRun.InterruptedAndResumedRunEqualsUninterrupted QuickRunResume.*
    IsotropicConvergence.* SimulateCli.* StressBookkeeping.DampingTakesNoLoadDuringShear)
set(BIAX_SLOW_biaxial BoxVariants.* SampleSize.* Messages.* StressBookkeeping.RelaxedPackingWithFrictionlessWalls
    StressBookkeeping.RelaxedPackingWithFrictionalWalls StressBookkeeping.HoldInMidShear)
set(BIAX_TEST_LIBS_camera biax_synthetic biax_tracking)
set(BIAX_TEST_LIBS_tracking biax_synthetic)
set(BIAX_TEST_LIBS_synthetic biax_tracking)
foreach(module common imageio camera tracking synthetic dem biaxial calibrate analysis study)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp)
  if(sources)
    add_executable(biax_${module}_tests ${sources})
    target_link_libraries(biax_${module}_tests PRIVATE biax_${module} ${BIAX_TEST_LIBS_${module}} GTest::gtest GTest::gtest_main OpenMP::OpenMP_CXX)
    # Tests compare against OpenCV's own codecs and write test videos, which biax itself never links.
    target_link_libraries(biax_${module}_tests PRIVATE ${OpenCV_LIBS})
    # A module's tests may reach its internal headers (src/*.h), as the fuzz targets do; the
    # installed headers (include/) are only what users call.
    target_include_directories(biax_${module}_tests PRIVATE ${PROJECT_SOURCE_DIR}/${module}/src)
    target_compile_definitions(biax_${module}_tests PRIVATE
      BIAX_SOURCE_DIR="${PROJECT_SOURCE_DIR}" BIAX_BINARY="$<TARGET_FILE:biax>")
    # Labels: the module's name, or <module>.runs_biax for the tests that run the biax binary (a
    # build without it, the sanitizer one, leaves them out) and <module>.slow for those above ~3 s
    # under the sanitizers (-O1 + ASan + UBSan, 2 cores), which are the same code paths at a
    # larger size. ctest -L matches a regular expression: -L tracking selects all three, and
    # .ci/sanitizers leaves out -LE "runs_biax|slow". (One label each: gtest_discover_tests
    # flattens a list of labels.)
    set(runs_biax "${BIAX_RUNS_BIAX_${module}}")
    set(slow "${BIAX_SLOW_${module}}")
    set(other "*")
    if(runs_biax OR slow)
      string(JOIN ":" other_not ${runs_biax} ${slow})
      set(other "-${other_not}")
    endif()
    gtest_discover_tests(biax_${module}_tests DISCOVERY_TIMEOUT 120 WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
                         TEST_FILTER "${other}" PROPERTIES LABELS ${module})
    if(runs_biax)
      string(JOIN ":" filter ${runs_biax})
      gtest_discover_tests(biax_${module}_tests DISCOVERY_TIMEOUT 120 WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
                           TEST_FILTER "${filter}" PROPERTIES LABELS ${module}.runs_biax)
    endif()
    if(slow)
      string(JOIN ":" filter ${slow})
      gtest_discover_tests(biax_${module}_tests DISCOVERY_TIMEOUT 120 WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
                           TEST_FILTER "${filter}" PROPERTIES LABELS ${module}.slow)
    endif()
  endif()
endforeach()
