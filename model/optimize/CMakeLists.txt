# avs_optimize: the cheapest tolerance plan for an accuracy requirement (avs optimize). A small
# log-barrier interior-point method in Eigen (barrier.h) under a branch and bound over fine/rough
# machining: the problems are tiny and dense (a few dozen variables, thousands of convex
# constraints), and the barrier method gives the duality-gap certificate directly.
add_library(avs_optimize barrier.cc tolerance_optimizer.cc)
add_library(avs::optimize ALIAS avs_optimize)
set_target_properties(avs_optimize PROPERTIES EXPORT_NAME optimize)
target_link_libraries(avs_optimize PUBLIC avs_model)
