// over: composites one image file over another with comp's C++ API.
//
//     over FG BG OUT        OUT = FG over BG
//
// comp::read converts any file OpenImageIO reads to linear, premultiplied float RGBA (8- and
// 16-bit files are taken as sRGB, float files as linear, with comp's built-in colour config;
// a $OCIO config's roles and file rules otherwise); comp::over computes only the
// union of the two data windows; comp::write converts back for OUT's format and replaces
// OUT only when the whole file is written.
#include <exception>
#include <iostream>

#include <comp/composite.h>
#include <comp/error.h>
#include <comp/io.h>

int main(int argc, char** argv) {
    if (argc != 4) {
        std::cerr << "usage: " << argv[0] << " FG BG OUT   (OUT = FG over BG)\n";
        return 2;
    }
    try {
        const comp::Image fg = comp::read(argv[1]);
        const comp::Image bg = comp::read(argv[2]);
        comp::write(comp::over(fg, bg), argv[3]);
    } catch (const comp::Error& e) {  // names the file or the images that are to blame
        std::cerr << "over: " << e.what() << '\n';
        return 1;
    }
    return 0;
}
