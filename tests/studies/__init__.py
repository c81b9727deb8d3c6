"""Tests of the chapter III studies (equivsys.studies)."""
