# ftd_core: the algorithms, a pure library (no device I/O, no threads, no global state).
add_library(ftd_core
  common/result.cpp
  mpeg4/feature_points.cpp
  mpeg4/fap_table.cpp
  mpeg4/fapu.cpp
  mpeg4/head_pose.cpp
  mpeg4/head_pose_3d.cpp
  mpeg4/mean_face_3d.cpp
  mpeg4/faps.cpp
  mpeg4/ibug68.cpp
  mpeg4/fap_file.cpp
  mpeg4/fap_limits.cpp
  mpeg4/fap_ease.cpp
  mpeg4/pose_free_faps.cpp
  face/face_landmarker.cpp
  face/frontal_face_detector.cpp
  face/linear_resample.cpp
  face/face_features.cpp
  geometry/piecewise_affine.cpp
  ftd/face_geometry.cpp
  ftd/eri.cpp
  ftd/pca.cpp
  ftd/binary_io.cpp
  ftd/regressor.cpp
  ftd/model.cpp
  ftd/regions.cpp
  ftd/trainer.cpp
  track/one_euro.cpp
  track/face_shape.cpp
  track/neutral_calibrator.cpp
  track/face_tracker.cpp
  track/face_appearance.cpp
  synth/target.cpp
  synth/target_warp.cpp
  synth/head_turn.cpp
  synth/ratio_transfer.cpp
  synth/mouth.cpp
  synth/skin.cpp
  synth/eyelids.cpp
  synth/composite_alpha.cpp
  synth/synthesizer.cpp
  synth/response.cpp
)
target_include_directories(ftd_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ftd_core PUBLIC opencv_core opencv_imgproc opencv_photo Eigen3::Eigen
                               PRIVATE dlib::dlib ${LIBSVM_LIBRARY} ZLIB::ZLIB ftd_warnings)
target_include_directories(ftd_core SYSTEM PRIVATE ${LIBSVM_INCLUDE_DIR})
# The ASan build compiles at -O1, except two files. The landmarker at -O2 (still instrumented):
# its shape fit and dlib's model loading are most of the CPU of every test that runs a real
# program (ftd-train on 60 frames of franck under ASan: 34 s of CPU at -O1, 22 s at -O2). dlib's
# face detector, third-party code alone in its file (frontal_face_detector.hpp says why), at -O2
# without the sanitizers, as uninstrumented as OpenCV: its compile 54 s of CPU instrumented, 10 s
# not, and the detection that was most of those programs' CPU runs at the dev build's speed.
if(_ftd_sanitize STREQUAL "address" OR _ftd_sanitize STREQUAL "on")
  set_source_files_properties(face/face_landmarker.cpp PROPERTIES COMPILE_OPTIONS -O2)
  set_source_files_properties(face/frontal_face_detector.cpp PROPERTIES COMPILE_OPTIONS "-O2;-fno-sanitize=all")
endif()
