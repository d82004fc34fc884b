"""The controllers of the passive arm, knowing nothing of FMI: fuzzy system
(:mod:`.fuzzy`), sliding laws (:mod:`.sliding`), references (:mod:`.reference`), nominal
model (:mod:`.nominal`), brake supervisor (:mod:`.supervisor`), current loop of the voltage
output (:mod:`.current_loop`) and the digital controller combining them
(:mod:`.digital`)."""
