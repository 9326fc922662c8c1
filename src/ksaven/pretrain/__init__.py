"""Pretraining of the perception modules: the data sets now (vision); the classifiers and their loops come
with the classifiers issue."""
