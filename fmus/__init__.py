"""The FMUs: the framework every model's FMI class is built on (:mod:`.framework`, the only
module importing pythonfmu besides the build), the models (:mod:`.models`) and their build
(:mod:`.build`)."""
