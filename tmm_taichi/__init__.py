"""tmm_taichi"""
