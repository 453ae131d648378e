/* Byte codec of uwb_peer_msg_t; the layout table is in uwb_peer_msg.h. */
#include "uwb_peer_msg.h"

#include <math.h>
#include <string.h>

_Static_assert(sizeof(float) == 4, "wire format carries IEEE-754 binary32");

/* Byte-wise table of CRC-16/CCITT-FALSE (poly 0x1021): entry b is the CRC
 * register after shifting byte b through it; 512 bytes of flash for an 8x
 * faster checksum (the simulator checks every peer message). */
static const uint16_t kCrc16Table[256] = {
    0x0000u, 0x1021u, 0x2042u, 0x3063u, 0x4084u, 0x50A5u, 0x60C6u, 0x70E7u,
    0x8108u, 0x9129u, 0xA14Au, 0xB16Bu, 0xC18Cu, 0xD1ADu, 0xE1CEu, 0xF1EFu,
    0x1231u, 0x0210u, 0x3273u, 0x2252u, 0x52B5u, 0x4294u, 0x72F7u, 0x62D6u,
    0x9339u, 0x8318u, 0xB37Bu, 0xA35Au, 0xD3BDu, 0xC39Cu, 0xF3FFu, 0xE3DEu,
    0x2462u, 0x3443u, 0x0420u, 0x1401u, 0x64E6u, 0x74C7u, 0x44A4u, 0x5485u,
    0xA56Au, 0xB54Bu, 0x8528u, 0x9509u, 0xE5EEu, 0xF5CFu, 0xC5ACu, 0xD58Du,
    0x3653u, 0x2672u, 0x1611u, 0x0630u, 0x76D7u, 0x66F6u, 0x5695u, 0x46B4u,
    0xB75Bu, 0xA77Au, 0x9719u, 0x8738u, 0xF7DFu, 0xE7FEu, 0xD79Du, 0xC7BCu,
    0x48C4u, 0x58E5u, 0x6886u, 0x78A7u, 0x0840u, 0x1861u, 0x2802u, 0x3823u,
    0xC9CCu, 0xD9EDu, 0xE98Eu, 0xF9AFu, 0x8948u, 0x9969u, 0xA90Au, 0xB92Bu,
    0x5AF5u, 0x4AD4u, 0x7AB7u, 0x6A96u, 0x1A71u, 0x0A50u, 0x3A33u, 0x2A12u,
    0xDBFDu, 0xCBDCu, 0xFBBFu, 0xEB9Eu, 0x9B79u, 0x8B58u, 0xBB3Bu, 0xAB1Au,
    0x6CA6u, 0x7C87u, 0x4CE4u, 0x5CC5u, 0x2C22u, 0x3C03u, 0x0C60u, 0x1C41u,
    0xEDAEu, 0xFD8Fu, 0xCDECu, 0xDDCDu, 0xAD2Au, 0xBD0Bu, 0x8D68u, 0x9D49u,
    0x7E97u, 0x6EB6u, 0x5ED5u, 0x4EF4u, 0x3E13u, 0x2E32u, 0x1E51u, 0x0E70u,
    0xFF9Fu, 0xEFBEu, 0xDFDDu, 0xCFFCu, 0xBF1Bu, 0xAF3Au, 0x9F59u, 0x8F78u,
    0x9188u, 0x81A9u, 0xB1CAu, 0xA1EBu, 0xD10Cu, 0xC12Du, 0xF14Eu, 0xE16Fu,
    0x1080u, 0x00A1u, 0x30C2u, 0x20E3u, 0x5004u, 0x4025u, 0x7046u, 0x6067u,
    0x83B9u, 0x9398u, 0xA3FBu, 0xB3DAu, 0xC33Du, 0xD31Cu, 0xE37Fu, 0xF35Eu,
    0x02B1u, 0x1290u, 0x22F3u, 0x32D2u, 0x4235u, 0x5214u, 0x6277u, 0x7256u,
    0xB5EAu, 0xA5CBu, 0x95A8u, 0x8589u, 0xF56Eu, 0xE54Fu, 0xD52Cu, 0xC50Du,
    0x34E2u, 0x24C3u, 0x14A0u, 0x0481u, 0x7466u, 0x6447u, 0x5424u, 0x4405u,
    0xA7DBu, 0xB7FAu, 0x8799u, 0x97B8u, 0xE75Fu, 0xF77Eu, 0xC71Du, 0xD73Cu,
    0x26D3u, 0x36F2u, 0x0691u, 0x16B0u, 0x6657u, 0x7676u, 0x4615u, 0x5634u,
    0xD94Cu, 0xC96Du, 0xF90Eu, 0xE92Fu, 0x99C8u, 0x89E9u, 0xB98Au, 0xA9ABu,
    0x5844u, 0x4865u, 0x7806u, 0x6827u, 0x18C0u, 0x08E1u, 0x3882u, 0x28A3u,
    0xCB7Du, 0xDB5Cu, 0xEB3Fu, 0xFB1Eu, 0x8BF9u, 0x9BD8u, 0xABBBu, 0xBB9Au,
    0x4A75u, 0x5A54u, 0x6A37u, 0x7A16u, 0x0AF1u, 0x1AD0u, 0x2AB3u, 0x3A92u,
    0xFD2Eu, 0xED0Fu, 0xDD6Cu, 0xCD4Du, 0xBDAAu, 0xAD8Bu, 0x9DE8u, 0x8DC9u,
    0x7C26u, 0x6C07u, 0x5C64u, 0x4C45u, 0x3CA2u, 0x2C83u, 0x1CE0u, 0x0CC1u,
    0xEF1Fu, 0xFF3Eu, 0xCF5Du, 0xDF7Cu, 0xAF9Bu, 0xBFBAu, 0x8FD9u, 0x9FF8u,
    0x6E17u, 0x7E36u, 0x4E55u, 0x5E74u, 0x2E93u, 0x3EB2u, 0x0ED1u, 0x1EF0u,
};

/* Four bytes per step ("slice by 4"): the CRC is linear, so a byte's effect
 * after k more bytes is a table of its own, T_{k+1}[x] = shift(T_k[x]) with
 * shift(c) = (c << 8) ^ T[c >> 8] (16 bits), and the four lookups of a step do
 * not depend on each other. 1.5 KB more flash than the byte-wise loop for a
 * quarter of its dependency chain: the simulator checks ~600 bytes per
 * pairwise exchange (6 % of a run's instructions byte-wise). */
static const uint16_t kCrc16Table2[256] = {
    0x0000u, 0x3331u, 0x6662u, 0x5553u, 0xCCC4u, 0xFFF5u, 0xAAA6u, 0x9997u,
    0x89A9u, 0xBA98u, 0xEFCBu, 0xDCFAu, 0x456Du, 0x765Cu, 0x230Fu, 0x103Eu,
    0x0373u, 0x3042u, 0x6511u, 0x5620u, 0xCFB7u, 0xFC86u, 0xA9D5u, 0x9AE4u,
    0x8ADAu, 0xB9EBu, 0xECB8u, 0xDF89u, 0x461Eu, 0x752Fu, 0x207Cu, 0x134Du,
    0x06E6u, 0x35D7u, 0x6084u, 0x53B5u, 0xCA22u, 0xF913u, 0xAC40u, 0x9F71u,
    0x8F4Fu, 0xBC7Eu, 0xE92Du, 0xDA1Cu, 0x438Bu, 0x70BAu, 0x25E9u, 0x16D8u,
    0x0595u, 0x36A4u, 0x63F7u, 0x50C6u, 0xC951u, 0xFA60u, 0xAF33u, 0x9C02u,
    0x8C3Cu, 0xBF0Du, 0xEA5Eu, 0xD96Fu, 0x40F8u, 0x73C9u, 0x269Au, 0x15ABu,
    0x0DCCu, 0x3EFDu, 0x6BAEu, 0x589Fu, 0xC108u, 0xF239u, 0xA76Au, 0x945Bu,
    0x8465u, 0xB754u, 0xE207u, 0xD136u, 0x48A1u, 0x7B90u, 0x2EC3u, 0x1DF2u,
    0x0EBFu, 0x3D8Eu, 0x68DDu, 0x5BECu, 0xC27Bu, 0xF14Au, 0xA419u, 0x9728u,
    0x8716u, 0xB427u, 0xE174u, 0xD245u, 0x4BD2u, 0x78E3u, 0x2DB0u, 0x1E81u,
    0x0B2Au, 0x381Bu, 0x6D48u, 0x5E79u, 0xC7EEu, 0xF4DFu, 0xA18Cu, 0x92BDu,
    0x8283u, 0xB1B2u, 0xE4E1u, 0xD7D0u, 0x4E47u, 0x7D76u, 0x2825u, 0x1B14u,
    0x0859u, 0x3B68u, 0x6E3Bu, 0x5D0Au, 0xC49Du, 0xF7ACu, 0xA2FFu, 0x91CEu,
    0x81F0u, 0xB2C1u, 0xE792u, 0xD4A3u, 0x4D34u, 0x7E05u, 0x2B56u, 0x1867u,
    0x1B98u, 0x28A9u, 0x7DFAu, 0x4ECBu, 0xD75Cu, 0xE46Du, 0xB13Eu, 0x820Fu,
    0x9231u, 0xA100u, 0xF453u, 0xC762u, 0x5EF5u, 0x6DC4u, 0x3897u, 0x0BA6u,
    0x18EBu, 0x2BDAu, 0x7E89u, 0x4DB8u, 0xD42Fu, 0xE71Eu, 0xB24Du, 0x817Cu,
    0x9142u, 0xA273u, 0xF720u, 0xC411u, 0x5D86u, 0x6EB7u, 0x3BE4u, 0x08D5u,
    0x1D7Eu, 0x2E4Fu, 0x7B1Cu, 0x482Du, 0xD1BAu, 0xE28Bu, 0xB7D8u, 0x84E9u,
    0x94D7u, 0xA7E6u, 0xF2B5u, 0xC184u, 0x5813u, 0x6B22u, 0x3E71u, 0x0D40u,
    0x1E0Du, 0x2D3Cu, 0x786Fu, 0x4B5Eu, 0xD2C9u, 0xE1F8u, 0xB4ABu, 0x879Au,
    0x97A4u, 0xA495u, 0xF1C6u, 0xC2F7u, 0x5B60u, 0x6851u, 0x3D02u, 0x0E33u,
    0x1654u, 0x2565u, 0x7036u, 0x4307u, 0xDA90u, 0xE9A1u, 0xBCF2u, 0x8FC3u,
    0x9FFDu, 0xACCCu, 0xF99Fu, 0xCAAEu, 0x5339u, 0x6008u, 0x355Bu, 0x066Au,
    0x1527u, 0x2616u, 0x7345u, 0x4074u, 0xD9E3u, 0xEAD2u, 0xBF81u, 0x8CB0u,
    0x9C8Eu, 0xAFBFu, 0xFAECu, 0xC9DDu, 0x504Au, 0x637Bu, 0x3628u, 0x0519u,
    0x10B2u, 0x2383u, 0x76D0u, 0x45E1u, 0xDC76u, 0xEF47u, 0xBA14u, 0x8925u,
    0x991Bu, 0xAA2Au, 0xFF79u, 0xCC48u, 0x55DFu, 0x66EEu, 0x33BDu, 0x008Cu,
    0x13C1u, 0x20F0u, 0x75A3u, 0x4692u, 0xDF05u, 0xEC34u, 0xB967u, 0x8A56u,
    0x9A68u, 0xA959u, 0xFC0Au, 0xCF3Bu, 0x56ACu, 0x659Du, 0x30CEu, 0x03FFu,
};

static const uint16_t kCrc16Table3[256] = {
    0x0000u, 0x3730u, 0x6E60u, 0x5950u, 0xDCC0u, 0xEBF0u, 0xB2A0u, 0x8590u,
    0xA9A1u, 0x9E91u, 0xC7C1u, 0xF0F1u, 0x7561u, 0x4251u, 0x1B01u, 0x2C31u,
    0x4363u, 0x7453u, 0x2D03u, 0x1A33u, 0x9FA3u, 0xA893u, 0xF1C3u, 0xC6F3u,
    0xEAC2u, 0xDDF2u, 0x84A2u, 0xB392u, 0x3602u, 0x0132u, 0x5862u, 0x6F52u,
    0x86C6u, 0xB1F6u, 0xE8A6u, 0xDF96u, 0x5A06u, 0x6D36u, 0x3466u, 0x0356u,
    0x2F67u, 0x1857u, 0x4107u, 0x7637u, 0xF3A7u, 0xC497u, 0x9DC7u, 0xAAF7u,
    0xC5A5u, 0xF295u, 0xABC5u, 0x9CF5u, 0x1965u, 0x2E55u, 0x7705u, 0x4035u,
    0x6C04u, 0x5B34u, 0x0264u, 0x3554u, 0xB0C4u, 0x87F4u, 0xDEA4u, 0xE994u,
    0x1DADu, 0x2A9Du, 0x73CDu, 0x44FDu, 0xC16Du, 0xF65Du, 0xAF0Du, 0x983Du,
    0xB40Cu, 0x833Cu, 0xDA6Cu, 0xED5Cu, 0x68CCu, 0x5FFCu, 0x06ACu, 0x319Cu,
    0x5ECEu, 0x69FEu, 0x30AEu, 0x079Eu, 0x820Eu, 0xB53Eu, 0xEC6Eu, 0xDB5Eu,
    0xF76Fu, 0xC05Fu, 0x990Fu, 0xAE3Fu, 0x2BAFu, 0x1C9Fu, 0x45CFu, 0x72FFu,
    0x9B6Bu, 0xAC5Bu, 0xF50Bu, 0xC23Bu, 0x47ABu, 0x709Bu, 0x29CBu, 0x1EFBu,
    0x32CAu, 0x05FAu, 0x5CAAu, 0x6B9Au, 0xEE0Au, 0xD93Au, 0x806Au, 0xB75Au,
    0xD808u, 0xEF38u, 0xB668u, 0x8158u, 0x04C8u, 0x33F8u, 0x6AA8u, 0x5D98u,
    0x71A9u, 0x4699u, 0x1FC9u, 0x28F9u, 0xAD69u, 0x9A59u, 0xC309u, 0xF439u,
    0x3B5Au, 0x0C6Au, 0x553Au, 0x620Au, 0xE79Au, 0xD0AAu, 0x89FAu, 0xBECAu,
    0x92FBu, 0xA5CBu, 0xFC9Bu, 0xCBABu, 0x4E3Bu, 0x790Bu, 0x205Bu, 0x176Bu,
    0x7839u, 0x4F09u, 0x1659u, 0x2169u, 0xA4F9u, 0x93C9u, 0xCA99u, 0xFDA9u,
    0xD198u, 0xE6A8u, 0xBFF8u, 0x88C8u, 0x0D58u, 0x3A68u, 0x6338u, 0x5408u,
    0xBD9Cu, 0x8AACu, 0xD3FCu, 0xE4CCu, 0x615Cu, 0x566Cu, 0x0F3Cu, 0x380Cu,
    0x143Du, 0x230Du, 0x7A5Du, 0x4D6Du, 0xC8FDu, 0xFFCDu, 0xA69Du, 0x91ADu,
    0xFEFFu, 0xC9CFu, 0x909Fu, 0xA7AFu, 0x223Fu, 0x150Fu, 0x4C5Fu, 0x7B6Fu,
    0x575Eu, 0x606Eu, 0x393Eu, 0x0E0Eu, 0x8B9Eu, 0xBCAEu, 0xE5FEu, 0xD2CEu,
    0x26F7u, 0x11C7u, 0x4897u, 0x7FA7u, 0xFA37u, 0xCD07u, 0x9457u, 0xA367u,
    0x8F56u, 0xB866u, 0xE136u, 0xD606u, 0x5396u, 0x64A6u, 0x3DF6u, 0x0AC6u,
    0x6594u, 0x52A4u, 0x0BF4u, 0x3CC4u, 0xB954u, 0x8E64u, 0xD734u, 0xE004u,
    0xCC35u, 0xFB05u, 0xA255u, 0x9565u, 0x10F5u, 0x27C5u, 0x7E95u, 0x49A5u,
    0xA031u, 0x9701u, 0xCE51u, 0xF961u, 0x7CF1u, 0x4BC1u, 0x1291u, 0x25A1u,
    0x0990u, 0x3EA0u, 0x67F0u, 0x50C0u, 0xD550u, 0xE260u, 0xBB30u, 0x8C00u,
    0xE352u, 0xD462u, 0x8D32u, 0xBA02u, 0x3F92u, 0x08A2u, 0x51F2u, 0x66C2u,
    0x4AF3u, 0x7DC3u, 0x2493u, 0x13A3u, 0x9633u, 0xA103u, 0xF853u, 0xCF63u,
};

static const uint16_t kCrc16Table4[256] = {
    0x0000u, 0x76B4u, 0xED68u, 0x9BDCu, 0xCAF1u, 0xBC45u, 0x2799u, 0x512Du,
    0x85C3u, 0xF377u, 0x68ABu, 0x1E1Fu, 0x4F32u, 0x3986u, 0xA25Au, 0xD4EEu,
    0x1BA7u, 0x6D13u, 0xF6CFu, 0x807Bu, 0xD156u, 0xA7E2u, 0x3C3Eu, 0x4A8Au,
    0x9E64u, 0xE8D0u, 0x730Cu, 0x05B8u, 0x5495u, 0x2221u, 0xB9FDu, 0xCF49u,
    0x374Eu, 0x41FAu, 0xDA26u, 0xAC92u, 0xFDBFu, 0x8B0Bu, 0x10D7u, 0x6663u,
    0xB28Du, 0xC439u, 0x5FE5u, 0x2951u, 0x787Cu, 0x0EC8u, 0x9514u, 0xE3A0u,
    0x2CE9u, 0x5A5Du, 0xC181u, 0xB735u, 0xE618u, 0x90ACu, 0x0B70u, 0x7DC4u,
    0xA92Au, 0xDF9Eu, 0x4442u, 0x32F6u, 0x63DBu, 0x156Fu, 0x8EB3u, 0xF807u,
    0x6E9Cu, 0x1828u, 0x83F4u, 0xF540u, 0xA46Du, 0xD2D9u, 0x4905u, 0x3FB1u,
    0xEB5Fu, 0x9DEBu, 0x0637u, 0x7083u, 0x21AEu, 0x571Au, 0xCCC6u, 0xBA72u,
    0x753Bu, 0x038Fu, 0x9853u, 0xEEE7u, 0xBFCAu, 0xC97Eu, 0x52A2u, 0x2416u,
    0xF0F8u, 0x864Cu, 0x1D90u, 0x6B24u, 0x3A09u, 0x4CBDu, 0xD761u, 0xA1D5u,
    0x59D2u, 0x2F66u, 0xB4BAu, 0xC20Eu, 0x9323u, 0xE597u, 0x7E4Bu, 0x08FFu,
    0xDC11u, 0xAAA5u, 0x3179u, 0x47CDu, 0x16E0u, 0x6054u, 0xFB88u, 0x8D3Cu,
    0x4275u, 0x34C1u, 0xAF1Du, 0xD9A9u, 0x8884u, 0xFE30u, 0x65ECu, 0x1358u,
    0xC7B6u, 0xB102u, 0x2ADEu, 0x5C6Au, 0x0D47u, 0x7BF3u, 0xE02Fu, 0x969Bu,
    0xDD38u, 0xAB8Cu, 0x3050u, 0x46E4u, 0x17C9u, 0x617Du, 0xFAA1u, 0x8C15u,
    0x58FBu, 0x2E4Fu, 0xB593u, 0xC327u, 0x920Au, 0xE4BEu, 0x7F62u, 0x09D6u,
    0xC69Fu, 0xB02Bu, 0x2BF7u, 0x5D43u, 0x0C6Eu, 0x7ADAu, 0xE106u, 0x97B2u,
    0x435Cu, 0x35E8u, 0xAE34u, 0xD880u, 0x89ADu, 0xFF19u, 0x64C5u, 0x1271u,
    0xEA76u, 0x9CC2u, 0x071Eu, 0x71AAu, 0x2087u, 0x5633u, 0xCDEFu, 0xBB5Bu,
    0x6FB5u, 0x1901u, 0x82DDu, 0xF469u, 0xA544u, 0xD3F0u, 0x482Cu, 0x3E98u,
    0xF1D1u, 0x8765u, 0x1CB9u, 0x6A0Du, 0x3B20u, 0x4D94u, 0xD648u, 0xA0FCu,
    0x7412u, 0x02A6u, 0x997Au, 0xEFCEu, 0xBEE3u, 0xC857u, 0x538Bu, 0x253Fu,
    0xB3A4u, 0xC510u, 0x5ECCu, 0x2878u, 0x7955u, 0x0FE1u, 0x943Du, 0xE289u,
    0x3667u, 0x40D3u, 0xDB0Fu, 0xADBBu, 0xFC96u, 0x8A22u, 0x11FEu, 0x674Au,
    0xA803u, 0xDEB7u, 0x456Bu, 0x33DFu, 0x62F2u, 0x1446u, 0x8F9Au, 0xF92Eu,
    0x2DC0u, 0x5B74u, 0xC0A8u, 0xB61Cu, 0xE731u, 0x9185u, 0x0A59u, 0x7CEDu,
    0x84EAu, 0xF25Eu, 0x6982u, 0x1F36u, 0x4E1Bu, 0x38AFu, 0xA373u, 0xD5C7u,
    0x0129u, 0x779Du, 0xEC41u, 0x9AF5u, 0xCBD8u, 0xBD6Cu, 0x26B0u, 0x5004u,
    0x9F4Du, 0xE9F9u, 0x7225u, 0x0491u, 0x55BCu, 0x2308u, 0xB8D4u, 0xCE60u,
    0x1A8Eu, 0x6C3Au, 0xF7E6u, 0x8152u, 0xD07Fu, 0xA6CBu, 0x3D17u, 0x4BA3u,
};

uint16_t uwb_crc16_ccitt(const uint8_t *data, size_t len) {
  uint16_t crc = 0xFFFFu;
  size_t i = 0;
  for (; i + 3u < len; i += 4u) {
    crc = (uint16_t)(kCrc16Table4[(uint8_t)((crc >> 8) ^ data[i])] ^ kCrc16Table3[(uint8_t)((crc & 0xFFu) ^ data[i + 1u])] ^
                     kCrc16Table2[data[i + 2u]] ^ kCrc16Table[data[i + 3u]]);
  }
  for (; i < len; ++i) crc = (uint16_t)((uint16_t)(crc << 8) ^ kCrc16Table[(uint8_t)((crc >> 8) ^ data[i])]);
  return crc;
}

/* ---- wire version 3 (layouts in uwb_peer_msg.h) ---- */

_Static_assert(UWB_FRAME_HDR_BYTES + UWB_TS_BYTES + 5u * 4u + 1u == UWB_PEER_MSG_BYTES, "Final layout");
_Static_assert(UWB_FRAME_HDR_BYTES + 2u + 4u * 19u == UWB_PW_REPORT_BYTES, "REPORT layout");
_Static_assert(1u + 4u * (2u + 11u + 12u) == UWB_PW_REQ_A_TAIL_BYTES, "REQ_A layout");
_Static_assert(UWB_FRAME_HDR_BYTES + 1u + UWB_PW_REQ_A_TAIL_BYTES == UWB_PW_REQ_A_BYTES, "REQ_A layout");
_Static_assert(UWB_FRAME_HDR_BYTES + UWB_TS_BYTES + 4u * 25u == UWB_PW_REQ_B_BYTES, "REQ_B layout");
/* With the 12-byte trailer every frame fits the DW1000's 125-byte payload. */
_Static_assert(UWB_PW_REQ_B_FRAME_BYTES <= UWB_DW1000_MAX_PAYLOAD, "REQ_B fits a standard DW1000 frame");
_Static_assert(UWB_FRAME_HDR_BYTES + 8u + UWB_PW_REQ_A_TAIL_BYTES + 12u <= UWB_DW1000_MAX_PAYLOAD,
               "Poll-PW (Poll + REQ_A tail) fits a standard DW1000 frame");

int uwb_frame_type_is_old(uint8_t type) {
  return (type >= 0xA1u && type <= 0xA3u) || (type >= 0xC1u && type <= 0xC3u);
}

static void put_u32(uint8_t *p, uint32_t v) {
  for (unsigned i = 0; i < 4u; i++) p[i] = (uint8_t)(v >> (8u * i));
}

static uint32_t get_u32(const uint8_t *p) {
  uint32_t v = 0;
  for (unsigned i = 0; i < 4u; i++) v |= (uint32_t)p[i] << (8u * i);
  return v;
}

/* Ra, Da as u32 (uwb_peer_msg.h). FIELD if a delta does not fit. */
static int ts_check(uint64_t t_tx_poll, uint64_t t_rx_answer, uint64_t t_tx_final) {
  const uint64_t ra = (t_rx_answer - t_tx_poll) & UWB_TICKS_MASK_40;
  const uint64_t da = (t_tx_final - t_rx_answer) & UWB_TICKS_MASK_40;
  return ra <= UWB_TS_DELTA_MAX && da <= UWB_TS_DELTA_MAX ? 0 : UWB_PEER_MSG_ERR_FIELD;
}

static void put_ts(uint8_t *p, uint64_t t_tx_poll, uint64_t t_rx_answer, uint64_t t_tx_final) {
  const uint64_t ra = (t_rx_answer - t_tx_poll) & UWB_TICKS_MASK_40;
  const uint64_t da = (t_tx_final - t_rx_answer) & UWB_TICKS_MASK_40;
  put_u32(p, (uint32_t)ra);
  put_u32(p + 4, (uint32_t)da);
}

/* The initiator's timestamps relative to its Poll's departure (t_tx_poll = 0):
 * DS-TWR uses their differences only. */
static void get_ts(const uint8_t *p, uint64_t *t_tx_poll, uint64_t *t_rx_answer, uint64_t *t_tx_final) {
  *t_tx_poll = 0u;
  *t_rx_answer = get_u32(p);
  *t_tx_final = *t_rx_answer + get_u32(p + 4);
}

/* memcpy keeps the bit pattern without aliasing UB; the shifts fix the byte order. */
static void put_f32(uint8_t *p, float f) {
  uint32_t u;
  memcpy(&u, &f, sizeof u);
  for (unsigned i = 0; i < 4u; i++) p[i] = (uint8_t)(u >> (8u * i));
}

static float get_f32(const uint8_t *p) {
  uint32_t u = 0;
  for (unsigned i = 0; i < 4u; i++) u |= (uint32_t)p[i] << (8u * i);
  float f;
  memcpy(&f, &u, sizeof f);
  return f;
}

static void put_hdr(uint8_t *buf, uint8_t type, uint8_t sender, uint8_t dest, uint8_t seq) {
  buf[0] = type;
  buf[1] = sender;
  buf[2] = dest;
  buf[3] = seq;
}

/* Length and type, in this order; then the ids (sender = dest is implausible). */
static int open_body(const uint8_t *buf, size_t len, size_t bytes, uint8_t type, uint8_t *sender, uint8_t *dest) {
  if (len < 1u) return UWB_PEER_MSG_ERR_SHORT;
  if (buf[0] != type) {
    if (uwb_frame_type_is_old(buf[0])) return UWB_PEER_MSG_ERR_OLD_VERSION;
    if (buf[0] == UWB_PW_TYPE_REQ_A || buf[0] == UWB_PW_TYPE_REQ_B || buf[0] == UWB_PW_TYPE_REPORT)
      return (type == UWB_PW_TYPE_REQ_A || type == UWB_PW_TYPE_REQ_B || type == UWB_PW_TYPE_REPORT)
                 ? UWB_PEER_MSG_ERR_KIND
                 : UWB_PEER_MSG_ERR_VERSION;
    return UWB_PEER_MSG_ERR_VERSION;
  }
  if (len < bytes) return UWB_PEER_MSG_ERR_SHORT;
  if (len > bytes) return UWB_PEER_MSG_ERR_OVERSIZED;
  *sender = buf[1];
  *dest = buf[2];
  if (*sender == *dest) return UWB_PEER_MSG_ERR_IMPLAUSIBLE;
  return 0;
}

/* Shared by encode and decode so nothing is sent that would be refused. */
static int check_fields(const uwb_peer_msg_t *m) {
  if (!isfinite(m->x_m) || !isfinite(m->y_m) || !isfinite(m->pxx_m2) || !isfinite(m->pxy_m2) ||
      !isfinite(m->pyy_m2)) {
    return UWB_PEER_MSG_ERR_NONFINITE;
  }
  if ((m->flags & (uint8_t)~UWB_PEER_MSG_FLAGS_KNOWN) != 0u) return UWB_PEER_MSG_ERR_FIELD;
  if ((m->flags & UWB_PEER_MSG_FLAG_COV_VALID) && (m->pxx_m2 < 0.0f || m->pyy_m2 < 0.0f)) {
    return UWB_PEER_MSG_ERR_FIELD;
  }
  return 0;
}

int uwb_peer_msg_encode(const uwb_peer_msg_t *m, uint8_t *buf, size_t cap) {
  if (m == NULL || buf == NULL) return UWB_PEER_MSG_ERR_ARG;
  if (cap < UWB_PEER_MSG_BYTES) return UWB_PEER_MSG_ERR_SHORT;
  int rc = check_fields(m);
  if (rc == 0) rc = ts_check(m->t_tx_poll_ticks, m->t_rx_answer_ticks, m->t_tx_final_ticks);
  if (rc != 0) return rc;
  put_hdr(buf, (uint8_t)UWB_PEER_MSG_VERSION, m->sender_id, m->dest_id, m->seq);
  put_ts(&buf[4], m->t_tx_poll_ticks, m->t_rx_answer_ticks, m->t_tx_final_ticks);
  put_f32(&buf[12], m->x_m);
  put_f32(&buf[16], m->y_m);
  put_f32(&buf[20], m->pxx_m2);
  put_f32(&buf[24], m->pxy_m2);
  put_f32(&buf[28], m->pyy_m2);
  buf[32] = m->flags;
  return (int)UWB_PEER_MSG_BYTES;
}

int uwb_peer_msg_decode(const uint8_t *buf, size_t len, uwb_peer_msg_t *out) {
  if (buf == NULL || out == NULL) return UWB_PEER_MSG_ERR_ARG;
  uwb_peer_msg_t m;
  int rc = open_body(buf, len, UWB_PEER_MSG_BYTES, (uint8_t)UWB_PEER_MSG_VERSION, &m.sender_id, &m.dest_id);
  if (rc != 0) return rc;
  m.seq = buf[3];
  get_ts(&buf[4], &m.t_tx_poll_ticks, &m.t_rx_answer_ticks, &m.t_tx_final_ticks);
  m.x_m = get_f32(&buf[12]);
  m.y_m = get_f32(&buf[16]);
  m.pxx_m2 = get_f32(&buf[20]);
  m.pxy_m2 = get_f32(&buf[24]);
  m.pyy_m2 = get_f32(&buf[28]);
  m.flags = buf[32];
  rc = check_fields(&m);
  if (rc != 0) return rc;
  *out = m;
  return 0;
}

const char *uwb_peer_msg_strerror(int err) {
  switch (err) {
    case 0: return "ok";
    case UWB_PEER_MSG_ERR_ARG: return "null argument";
    case UWB_PEER_MSG_ERR_SHORT: return "buffer too short";
    case UWB_PEER_MSG_ERR_OVERSIZED: return "buffer longer than a message";
    case UWB_PEER_MSG_ERR_VERSION: return "unknown version/type byte";
    case UWB_PEER_MSG_ERR_CRC: return "checksum mismatch";
    case UWB_PEER_MSG_ERR_NONFINITE: return "non-finite float field";
    case UWB_PEER_MSG_ERR_FIELD: return "invalid field (flags, negative variance, id, timestamps or CI weight outside (0, 1])";
    case UWB_PEER_MSG_ERR_KIND: return "pairwise frame of another kind";
    case UWB_PEER_MSG_ERR_OLD_VERSION: return "frame of an old wire version (no authentication)";
    case UWB_PEER_MSG_ERR_IMPLAUSIBLE: return "implausible contents (sender = destination, area, covariance or range)";
    default: return "unknown error";
  }
}

/* ---- the pairwise exchange ---- */

static int floats_finite(const float *f, size_t n) {
  for (size_t i = 0; i < n; i++)
    if (!isfinite(f[i])) return 0;
  return 1;
}

static void put_floats(uint8_t *p, const float *f, size_t n) {
  for (size_t i = 0; i < n; i++) put_f32(p + 4u * i, f[i]);
}

static void get_floats(const uint8_t *p, float *f, size_t n) {
  for (size_t i = 0; i < n; i++) f[i] = get_f32(p + 4u * i);
}

static int check_req_a(const uwb_pw_req_a_msg_t *m) {
  if (!isfinite(m->x_m) || !isfinite(m->y_m) || !floats_finite(m->pcol, 11u) || !floats_finite(m->sigma_r01, 12u))
    return UWB_PEER_MSG_ERR_NONFINITE;
  if ((m->h.flags & (uint8_t)~UWB_PW_REQ_FLAGS_KNOWN) != 0u) return UWB_PEER_MSG_ERR_FIELD;
  if (m->pcol[0] < 0.0f || m->pcol[2] < 0.0f) return UWB_PEER_MSG_ERR_FIELD; /* pxx, pyy */
  return 0;
}

/* The CI weight of uwb_pairwise.h: 0 < omega <= 1. */
static int omega_ok(float w) { return w > 0.0f && w <= 1.0f; }

static int check_req_b(const uwb_pw_req_b_msg_t *m) {
  if (!floats_finite(m->sigma_r25, 24u) || !isfinite(m->omega)) return UWB_PEER_MSG_ERR_NONFINITE;
  if (!omega_ok(m->omega)) return UWB_PEER_MSG_ERR_FIELD;
  return 0;
}

static int check_report(const uwb_pw_report_msg_t *m) {
  if (!isfinite(m->range_m) || !isfinite(m->x_m) || !isfinite(m->y_m) || !isfinite(m->pxx_m2) ||
      !isfinite(m->pxy_m2) || !isfinite(m->pyy_m2) || !floats_finite(m->sigma_r01, 12u) || !isfinite(m->omega))
    return UWB_PEER_MSG_ERR_NONFINITE;
  if ((m->h.flags & (uint8_t)~UWB_PW_REPORT_FLAGS_KNOWN) != 0u) return UWB_PEER_MSG_ERR_FIELD;
  if (m->range_m < 0.0f || m->pxx_m2 < 0.0f || m->pyy_m2 < 0.0f) return UWB_PEER_MSG_ERR_FIELD;
  if (!omega_ok(m->omega)) return UWB_PEER_MSG_ERR_FIELD;
  return 0;
}

int uwb_pw_req_a_encode_tail(const uwb_pw_req_a_msg_t *m, uint8_t *buf, size_t cap) {
  if (m == NULL || buf == NULL) return UWB_PEER_MSG_ERR_ARG;
  if (cap < UWB_PW_REQ_A_TAIL_BYTES) return UWB_PEER_MSG_ERR_SHORT;
  const int rc = check_req_a(m);
  if (rc != 0) return rc;
  buf[0] = m->h.gen;
  put_f32(&buf[1], m->x_m);
  put_f32(&buf[5], m->y_m);
  put_floats(&buf[9], m->pcol, 11u);
  put_floats(&buf[53], m->sigma_r01, 12u);
  return (int)UWB_PW_REQ_A_TAIL_BYTES;
}

int uwb_pw_req_a_decode_tail(const uint8_t *buf, size_t len, uwb_pw_req_a_msg_t *out) {
  if (buf == NULL || out == NULL) return UWB_PEER_MSG_ERR_ARG;
  if (len < UWB_PW_REQ_A_TAIL_BYTES) return UWB_PEER_MSG_ERR_SHORT;
  if (len > UWB_PW_REQ_A_TAIL_BYTES) return UWB_PEER_MSG_ERR_OVERSIZED;
  uwb_pw_req_a_msg_t m = *out; /* the header fields and flags are the caller's */
  m.h.kind = UWB_PW_KIND_REQ_A;
  m.h.gen = buf[0];
  m.x_m = get_f32(&buf[1]);
  m.y_m = get_f32(&buf[5]);
  get_floats(&buf[9], m.pcol, 11u);
  get_floats(&buf[53], m.sigma_r01, 12u);
  const int rc = check_req_a(&m);
  if (rc != 0) return rc;
  *out = m;
  return 0;
}

int uwb_pw_req_a_encode(const uwb_pw_req_a_msg_t *m, uint8_t *buf, size_t cap) {
  if (m == NULL || buf == NULL) return UWB_PEER_MSG_ERR_ARG;
  if (cap < UWB_PW_REQ_A_BYTES) return UWB_PEER_MSG_ERR_SHORT;
  const int rc = uwb_pw_req_a_encode_tail(m, buf + UWB_FRAME_HDR_BYTES + 1u, cap - UWB_FRAME_HDR_BYTES - 1u);
  if (rc < 0) return rc;
  put_hdr(buf, (uint8_t)UWB_PW_TYPE_REQ_A, m->h.sender_id, m->h.dest_id, m->h.seq);
  buf[4] = m->h.flags;
  return (int)UWB_PW_REQ_A_BYTES;
}

int uwb_pw_req_a_decode(const uint8_t *buf, size_t len, uwb_pw_req_a_msg_t *out) {
  if (buf == NULL || out == NULL) return UWB_PEER_MSG_ERR_ARG;
  uwb_pw_req_a_msg_t m;
  memset(&m, 0, sizeof m);
  int rc = open_body(buf, len, UWB_PW_REQ_A_BYTES, (uint8_t)UWB_PW_TYPE_REQ_A, &m.h.sender_id, &m.h.dest_id);
  if (rc != 0) return rc;
  m.h.seq = buf[3];
  m.h.flags = buf[4];
  rc = uwb_pw_req_a_decode_tail(buf + UWB_FRAME_HDR_BYTES + 1u, UWB_PW_REQ_A_TAIL_BYTES, &m);
  if (rc != 0) return rc;
  *out = m;
  return 0;
}

int uwb_pw_req_b_encode(const uwb_pw_req_b_msg_t *m, uint8_t *buf, size_t cap) {
  if (m == NULL || buf == NULL) return UWB_PEER_MSG_ERR_ARG;
  if (cap < UWB_PW_REQ_B_BYTES) return UWB_PEER_MSG_ERR_SHORT;
  int rc = check_req_b(m);
  if (rc == 0) rc = ts_check(m->t_tx_poll_ticks, m->t_rx_answer_ticks, m->t_tx_final_ticks);
  if (rc != 0) return rc;
  put_hdr(buf, (uint8_t)UWB_PW_TYPE_REQ_B, m->h.sender_id, m->h.dest_id, m->h.seq);
  put_ts(&buf[4], m->t_tx_poll_ticks, m->t_rx_answer_ticks, m->t_tx_final_ticks);
  put_floats(&buf[12], m->sigma_r25, 24u);
  put_f32(&buf[108], m->omega);
  return (int)UWB_PW_REQ_B_BYTES;
}

int uwb_pw_req_b_decode(const uint8_t *buf, size_t len, uwb_pw_req_b_msg_t *out) {
  if (buf == NULL || out == NULL) return UWB_PEER_MSG_ERR_ARG;
  uwb_pw_req_b_msg_t m;
  memset(&m, 0, sizeof m);
  int rc = open_body(buf, len, UWB_PW_REQ_B_BYTES, (uint8_t)UWB_PW_TYPE_REQ_B, &m.h.sender_id, &m.h.dest_id);
  if (rc != 0) return rc;
  m.h.kind = UWB_PW_KIND_REQ_B;
  m.h.seq = buf[3];
  get_ts(&buf[4], &m.t_tx_poll_ticks, &m.t_rx_answer_ticks, &m.t_tx_final_ticks);
  get_floats(&buf[12], m.sigma_r25, 24u);
  m.omega = get_f32(&buf[108]);
  rc = check_req_b(&m);
  if (rc != 0) return rc;
  *out = m;
  return 0;
}

int uwb_pw_report_encode(const uwb_pw_report_msg_t *m, uint8_t *buf, size_t cap) {
  if (m == NULL || buf == NULL) return UWB_PEER_MSG_ERR_ARG;
  if (cap < UWB_PW_REPORT_BYTES) return UWB_PEER_MSG_ERR_SHORT;
  const int rc = check_report(m);
  if (rc != 0) return rc;
  put_hdr(buf, (uint8_t)UWB_PW_TYPE_REPORT, m->h.sender_id, m->h.dest_id, m->h.seq);
  buf[4] = m->h.gen;
  buf[5] = m->h.flags;
  const float head[6] = {m->range_m, m->x_m, m->y_m, m->pxx_m2, m->pxy_m2, m->pyy_m2};
  put_floats(&buf[6], head, 6u);
  put_floats(&buf[30], m->sigma_r01, 12u);
  put_f32(&buf[78], m->omega);
  return (int)UWB_PW_REPORT_BYTES;
}

int uwb_pw_report_decode(const uint8_t *buf, size_t len, uwb_pw_report_msg_t *out) {
  if (buf == NULL || out == NULL) return UWB_PEER_MSG_ERR_ARG;
  uwb_pw_report_msg_t m;
  memset(&m, 0, sizeof m);
  int rc = open_body(buf, len, UWB_PW_REPORT_BYTES, (uint8_t)UWB_PW_TYPE_REPORT, &m.h.sender_id, &m.h.dest_id);
  if (rc != 0) return rc;
  m.h.kind = UWB_PW_KIND_REPORT;
  m.h.seq = buf[3];
  m.h.gen = buf[4];
  m.h.flags = buf[5];
  float head[6];
  get_floats(&buf[6], head, 6u);
  m.range_m = head[0];
  m.x_m = head[1];
  m.y_m = head[2];
  m.pxx_m2 = head[3];
  m.pxy_m2 = head[4];
  m.pyy_m2 = head[5];
  get_floats(&buf[30], m.sigma_r01, 12u);
  m.omega = get_f32(&buf[78]);
  rc = check_report(&m);
  if (rc != 0) return rc;
  *out = m;
  return 0;
}

/* ---- plausibility ---- */

void uwb_plausible_set_area(uwb_plausible_t *p, float x_min_m, float x_max_m, float y_min_m, float y_max_m) {
  if (p == NULL) return;
  p->x_min_m = x_min_m;
  p->x_max_m = x_max_m;
  p->y_min_m = y_min_m;
  p->y_max_m = y_max_m;
  const float dx = x_max_m - x_min_m, dy = y_max_m - y_min_m;
  p->range_max_m = sqrtf(dx * dx + dy * dy) + 10.0f;
}

void uwb_plausible_default(uwb_plausible_t *p) {
  if (p == NULL) return;
  p->var_min_m2 = 1e-6f;
  p->var_max_m2 = 1e6f;
  uwb_plausible_set_area(p, -100.0f, 100.0f, -100.0f, 100.0f);
}

static int in_area(const uwb_plausible_t *p, float x, float y) {
  return x >= p->x_min_m && x <= p->x_max_m && y >= p->y_min_m && y <= p->y_max_m;
}

int uwb_plausible_state(const uwb_plausible_t *p, float x_m, float y_m, float pxx_m2, float pxy_m2, float pyy_m2) {
  if (p == NULL) return UWB_PEER_MSG_ERR_ARG;
  if (!in_area(p, x_m, y_m)) return UWB_PEER_MSG_ERR_IMPLAUSIBLE;
  /* the comparisons are false for NaN: refused too */
  if (!(pxx_m2 >= p->var_min_m2 && pxx_m2 <= p->var_max_m2 && pyy_m2 >= p->var_min_m2 && pyy_m2 <= p->var_max_m2))
    return UWB_PEER_MSG_ERR_IMPLAUSIBLE;
  /* positive definite: det > 0 with a relative margin for float rounding
   * (pxx pyy - pxy^2 > 1e-6 pxx pyy, i.e. |correlation| < 0.9999995) */
  const float pp = pxx_m2 * pyy_m2;
  if (!(pp - pxy_m2 * pxy_m2 > 1e-6f * pp)) return UWB_PEER_MSG_ERR_IMPLAUSIBLE;
  return 0;
}

int uwb_plausible_range(const uwb_plausible_t *p, float range_m) {
  if (p == NULL) return UWB_PEER_MSG_ERR_ARG;
  /* DS-TWR noise makes short ranges slightly negative: 1 m of slack below 0 */
  return range_m >= -1.0f && range_m <= p->range_max_m ? 0 : UWB_PEER_MSG_ERR_IMPLAUSIBLE;
}

int uwb_peer_msg_plausible(const uwb_plausible_t *p, const uwb_peer_msg_t *m) {
  if (p == NULL || m == NULL) return UWB_PEER_MSG_ERR_ARG;
  if (m->sender_id == m->dest_id) return UWB_PEER_MSG_ERR_IMPLAUSIBLE;
  if (m->flags & UWB_PEER_MSG_FLAG_COV_VALID) return uwb_plausible_state(p, m->x_m, m->y_m, m->pxx_m2, m->pxy_m2, m->pyy_m2);
  if ((m->flags & UWB_PEER_MSG_FLAG_POS_VALID) && !in_area(p, m->x_m, m->y_m)) return UWB_PEER_MSG_ERR_IMPLAUSIBLE;
  return 0;
}

int uwb_pw_req_a_plausible(const uwb_plausible_t *p, const uwb_pw_req_a_msg_t *m) {
  if (p == NULL || m == NULL) return UWB_PEER_MSG_ERR_ARG;
  if (m->h.sender_id == m->h.dest_id) return UWB_PEER_MSG_ERR_IMPLAUSIBLE;
  return uwb_plausible_state(p, m->x_m, m->y_m, m->pcol[0], m->pcol[1], m->pcol[2]);
}

int uwb_pw_report_plausible(const uwb_plausible_t *p, const uwb_pw_report_msg_t *m) {
  if (p == NULL || m == NULL) return UWB_PEER_MSG_ERR_ARG;
  if (m->h.sender_id == m->h.dest_id) return UWB_PEER_MSG_ERR_IMPLAUSIBLE;
  if (!(m->h.flags & UWB_PW_FLAG_COMMITTED)) return 0; /* a refusal: nothing in it is applied */
  const int rc = uwb_plausible_range(p, m->range_m);
  if (rc != 0) return rc;
  return uwb_plausible_state(p, m->x_m, m->y_m, m->pxx_m2, m->pxy_m2, m->pyy_m2);
}
