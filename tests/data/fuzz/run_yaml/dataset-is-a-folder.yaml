# The dataset descriptor is a folder: yaml-cpp let std::ios_base::failure ("Is a directory") escape.
dataset: .
