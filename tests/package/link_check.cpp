// An empty program: tests/CMakeLists.txt links one layer library whole into it (with the layers
// and packages that layer declares), so every symbol the layer uses must come from those.
int main() { return 0; }
