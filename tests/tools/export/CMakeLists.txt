# rqf-export: the ONNX model and .npz archive (unit), and a real checkpoint checked by Python's onnx and
# PyTorch (integration).
if(NOT TARGET rqf-export)
  return()
endif()
rqf_add_test(NAME policy_export_test SOURCES policy_export_test.cc LIBS rqf_policy_export LABELS unit)
rqf_add_test(NAME export_format_test SOURCES export_format_test.cc LIBS rqf_policy_export LABELS unit)
add_test(NAME export_test COMMAND ${RQF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/export_test.py)
set_tests_properties(export_test PROPERTIES LABELS integration TIMEOUT 300
                     ENVIRONMENT "RQF_TRAIN=${CMAKE_BINARY_DIR}/tools/train/rqf-train;RQF_EXPORT=${CMAKE_BINARY_DIR}/tools/export/rqf-export;RQF_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
add_test(NAME export_normalized_test COMMAND ${RQF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/export_normalized_test.py)
set_tests_properties(export_normalized_test PROPERTIES LABELS integration TIMEOUT 300
                     ENVIRONMENT "RQF_TRAIN=${CMAKE_BINARY_DIR}/tools/train/rqf-train;RQF_EXPORT=${CMAKE_BINARY_DIR}/tools/export/rqf-export;RQF_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
