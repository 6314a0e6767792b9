# rqf-report (Python 3 + matplotlib, Debian's /usr/bin/python3): from run directories to Fig. 2, Fig. 3 and
# Table I. The script and its modules are copied into this build folder; build/tools/report/rqf-report runs.
set(RQF_REPORT_MODULES textproto.py seed_statistics.py run_data.py paper_table.py paper_settings.py figures.py table1.py
                       learner_curves.py ablation_table.py strength_table.py recovery.py run_groups.py videos.py claims.py
                       readings.py run_notes.py broken_agent_table.py)
foreach(module ${RQF_REPORT_MODULES})
  configure_file(${module} ${CMAKE_CURRENT_BINARY_DIR}/${module} COPYONLY)
endforeach()
configure_file(rqf_report.py ${CMAKE_CURRENT_BINARY_DIR}/rqf-report COPYONLY
               FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ
                                WORLD_EXECUTE)
add_custom_target(rqf-report)  # nothing to compile; `--target rqf-report` is accepted like the others
# rqf-learner-curves: learner.csv files of any runs side by side (the same figure as rqf-report's learner.png).
configure_file(learner_curves.py ${CMAKE_CURRENT_BINARY_DIR}/rqf-learner-curves COPYONLY
               FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ
                                WORLD_EXECUTE)
# rqf-strength-table: the learning-strength screening (stable fraction, return, speed, flips, loss; CI over seeds).
configure_file(strength_table.py ${CMAKE_CURRENT_BINARY_DIR}/rqf-strength-table COPYONLY
               FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ
                                WORLD_EXECUTE)
# rqf-broken-agent-table: does a run come through its malfunction (loss on each side, the broken agent's target).
configure_file(broken_agent_table.py ${CMAKE_CURRENT_BINARY_DIR}/rqf-broken-agent-table COPYONLY
               FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ
                                WORLD_EXECUTE)
# rqf-ablation-table: one row per run of a screening ablation (divergence, Q, gap, greedy action, reward).
configure_file(ablation_table.py ${CMAKE_CURRENT_BINARY_DIR}/rqf-ablation-table COPYONLY
               FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ
                                WORLD_EXECUTE)
