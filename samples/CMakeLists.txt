# Samples land with issue 5.
