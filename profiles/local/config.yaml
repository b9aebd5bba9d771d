# Snakemake profile for one machine:  snakemake --profile profiles/local [--config preset=quick]
# (a simulation with resources.<engine>.tasks = 2 takes both cores of a 2-core machine).
cores: 2
rerun-incomplete: true
keep-going: true
printshellcmds: true
