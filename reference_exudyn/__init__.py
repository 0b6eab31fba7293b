"""reference_exudyn"""
