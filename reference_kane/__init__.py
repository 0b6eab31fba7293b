"""reference_kane"""
