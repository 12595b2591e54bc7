"""Report pages from metrics files and experiment records: ``pages`` registers every page."""
